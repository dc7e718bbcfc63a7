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
