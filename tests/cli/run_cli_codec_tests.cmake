# The .cager codec through the real `cager` binary: packs that verify
# themselves, the same bytes at any thread count, missed error budgets, and
# hostile files. Invoked by CTest with -DCAGER=<binary> -DWORK=<scratch dir>
# -DDATA=<shared data>; the real-data cases are skipped when DATA is absent.

file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

run_ok(demo demo -o ${WORK}/demo --frames 12 --resolution 16 --quiet)
set(IN ${WORK}/demo/input)

# Every output of `encode --pack` is byte-identical whatever the thread count.
function(same_bytes name a b)
  file(SHA256 ${a} ha)
  file(SHA256 ${b} hb)
  if(NOT ha STREQUAL hb)
    message(SEND_ERROR "[${name}] ${a} and ${b} differ")
  else()
    message(STATUS "[${name}] same bytes")
  endif()
endfunction()

function(threads_agree name mesh frames cage)
  foreach(t 1 2)
    run_ok(${name}-threads-${t} encode --mesh ${mesh} --frames ${frames} --cage ${cage}
           -o ${WORK}/${name}_t${t} --pack ${WORK}/${name}_t${t}.cager --threads ${t} --quiet)
  endforeach()
  same_bytes(${name}-cager ${WORK}/${name}_t1.cager ${WORK}/${name}_t2.cager)
  same_bytes(${name}-cage ${WORK}/${name}_t1/cage.obj ${WORK}/${name}_t2/cage.obj)
  same_bytes(${name}-cages ${WORK}/${name}_t1/cages.pc2 ${WORK}/${name}_t2/cages.pc2)
endfunction()

threads_agree(demo ${IN}/bar.obj ${IN}/bar.pc2 ${IN}/cage.obj)
if(EXISTS ${DATA}/horse-gallop/animation.pc2)
  set(H ${DATA}/horse-gallop)
  threads_agree(horse ${H}/reference.obj ${H}/animation.pc2 ${H}/cage.obj)
else()
  message(STATUS "[horse] skipped: no ${DATA}/horse-gallop")
endif()

# A --pack whose bit search cannot meet its 1% budget warns, and under
# --strict stops with nothing written. A still sequence fitted exactly
# (lsq, no regularization: an error of 1e-16) is one: any quantisation step
# adds more than 1% to it.
file(MAKE_DIRECTORY ${WORK}/still)
foreach(i 0 1 2)
  file(COPY_FILE ${IN}/bar.obj ${WORK}/still/f00${i}.obj)
endforeach()
set(still_args encode --mesh ${IN}/bar.obj --frames ${WORK}/still --cage ${IN}/cage.obj
    --solver lsq --reg none --quiet)
execute_process(COMMAND ${CAGER} ${still_args} -o ${WORK}/still_out --pack ${WORK}/still.cager
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "cager: warning: --pack: quantisation at 24 bits, the most, adds .* over its 1% budget")
  message(SEND_ERROR "[pack-budget-warns] expected success with a warning, got ${rc}:\n${err}")
else()
  file(READ ${WORK}/still_out/report.json report)
  string(JSON warning ERROR_VARIABLE jerr GET "${report}" warnings 0)
  string(JSON within ERROR_VARIABLE jerr2 GET "${report}" pack within_budget)
  if(jerr OR jerr2 OR NOT warning MATCHES "over its 1% budget" OR within)
    message(SEND_ERROR "[pack-budget-warns] report.json: warnings '${warning}' ${jerr}, within_budget '${within}' ${jerr2}")
  else()
    message(STATUS "[pack-budget-warns] ok")
  endif()
endif()
run_fail(pack-budget-strict "--strict: --pack: quantisation at 24 bits" ${still_args} --strict
         -o ${WORK}/still_strict --pack ${WORK}/still_strict.cager)
foreach(left ${WORK}/still_strict ${WORK}/still_strict.cager)
  if(EXISTS ${left})
    message(SEND_ERROR "[pack-budget-strict] left ${left} behind")
  endif()
endforeach()
# The bit search's budgets: both in report.json; inf lifts the Linf's (null
# in the JSON), a negative one is refused before anything is written.
set(budget_args encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj --quiet)
foreach(case "default;NUMBER" "inf;NULL")
  list(GET case 0 given)
  list(GET case 1 expect)
  set(extra "")
  if(NOT given STREQUAL "default")
    set(extra --pack-linf-budget ${given})
  endif()
  run_ok(pack-linf-${given} ${budget_args} ${extra} -o ${WORK}/budget_${given} --pack ${WORK}/budget_${given}.cager)
  file(READ ${WORK}/budget_${given}/report.json report)
  string(JSON linf_budget TYPE "${report}" pack linf_budget)
  string(JSON l2_budget GET "${report}" pack l2_budget)
  string(JSON linf_increase GET "${report}" pack linf_max_increase)
  if(NOT linf_budget STREQUAL expect OR NOT l2_budget EQUAL 0.01 OR linf_increase STREQUAL "")
    message(SEND_ERROR "[pack-linf-${given}] report.json pack: linf_budget a ${linf_budget} (expected ${expect}), "
                       "l2_budget '${l2_budget}', linf_max_increase '${linf_increase}'")
  endif()
endforeach()
run_fail(pack-linf-negative "--pack-linf-budget" ${budget_args} --pack-linf-budget -0.5
         -o ${WORK}/budget_negative --pack ${WORK}/budget_negative.cager)
if(EXISTS ${WORK}/budget_negative.cager)
  message(SEND_ERROR "[pack-linf-negative] left a .cager behind")
endif()
# Bits given by the user promise no budget: no warning.
execute_process(COMMAND ${CAGER} ${still_args} --bits 12 -o ${WORK}/still_bits --pack ${WORK}/still_bits.cager
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR err MATCHES "warning")
  message(SEND_ERROR "[pack-bits-no-budget] got ${rc}:\n${err}")
endif()

# A repeated-vertex triangle (f 1 1 2) in the mesh: --pack verifies its own
# file, and the reference points come back to the bit (the same as without
# that triangle: they are frame 0 of the point cache either way).
function(repeated_vertex name mesh frames cage)
  file(READ ${mesh} obj)
  file(WRITE ${WORK}/${name}_f112.obj "${obj}\nf 1 1 2\n")
  foreach(variant plain f112)
    if(variant STREQUAL "plain")
      set(m ${mesh})
    else()
      set(m ${WORK}/${name}_f112.obj)
    endif()
    run_ok(${name}-${variant}-pack encode --mesh ${m} --frames ${frames} --cage ${cage}
           -o ${WORK}/${name}_${variant} --pack ${WORK}/${name}_${variant}.cager --quiet)
    file(READ ${WORK}/${name}_${variant}/report.json report)
    string(JSON verified ERROR_VARIABLE jerr GET "${report}" pack verified)
    if(jerr OR NOT verified)
      message(SEND_ERROR "[${name}-${variant}-pack] report does not say the file was verified")
    endif()
    run_ok(${name}-${variant}-unpack unpack ${WORK}/${name}_${variant}.cager -o ${WORK}/${name}_${variant}.pc2
           --mesh-out ${WORK}/${name}_${variant}_ref.obj --quiet)
    file(STRINGS ${WORK}/${name}_${variant}_ref.obj v_${variant} REGEX "^v ")
  endforeach()
  list(LENGTH v_plain count)
  if(count EQUAL 0 OR NOT v_plain STREQUAL v_f112)
    message(SEND_ERROR "[${name}-f112] the reference points of the mesh with f 1 1 2 differ")
  else()
    message(STATUS "[${name}-f112] ${count} reference points bit-exact")
  endif()
endfunction()

repeated_vertex(demo ${IN}/bar.obj ${IN}/bar.pc2 ${IN}/cage.obj)
if(EXISTS ${DATA}/samba/animation.pc2)
  set(S ${DATA}/samba)
  repeated_vertex(samba ${S}/reference.obj ${S}/animation.pc2 ${S}/cage.obj)
else()
  message(STATUS "[samba] skipped: no ${DATA}/samba")
endif()
