# CLI tests of the streaming encode: --chunk-frames 1, 7 and 0 (the whole
# sequence in memory) give byte-identical cages.pc2, unknowns.npy, the --gltf
# cage animation and report.json (but for its timings and peak memory), for several solvers,
# coordinates and the temporal term.
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

run_ok(demo demo -o ${WORK}/demo -q)
set(IN ${WORK}/demo/input)

# report_without_timing(var file): report.json less what the clock and the
# memory of the run decide.
function(report_without_timing var file)
  file(READ "${file}" text)
  string(JSON text REMOVE "${text}" timings_ms)
  string(JSON text REMOVE "${text}" peak_rss_mb)
  set(${var} "${text}" PARENT_SCOPE)
endfunction()

# chunked_encode(name args...): the encode with chunks of 0, 7 and 1 frames
# into one folder (the report names it), each run's files kept aside.
function(chunked_encode name)
  foreach(chunk 0 7 1)
    run_ok(${name}_${chunk} encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj
           -o ${WORK}/${name} --chunk-frames ${chunk} -q ${ARGN})
    file(MAKE_DIRECTORY ${WORK}/${name}_${chunk})
    file(GLOB files ${WORK}/${name}/*)
    file(COPY ${files} DESTINATION ${WORK}/${name}_${chunk})
  endforeach()
  foreach(chunk 7 1)
    foreach(f cages.pc2 unknowns.npy cage.obj cages.glb cages.gltf)
      if(EXISTS ${WORK}/${name}_0/${f} OR EXISTS ${WORK}/${name}_${chunk}/${f})
        execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${WORK}/${name}_0/${f} ${WORK}/${name}_${chunk}/${f}
                        RESULT_VARIABLE differ)
        if(differ)
          message(SEND_ERROR "[${name}] ${f} differs between --chunk-frames 0 and ${chunk}")
        endif()
      endif()
    endforeach()
    report_without_timing(whole ${WORK}/${name}_0/report.json)
    report_without_timing(chunked ${WORK}/${name}_${chunk}/report.json)
    string(JSON same EQUAL "${whole}" "${chunked}")
    if(NOT same)
      message(SEND_ERROR "[${name}] report.json differs between --chunk-frames 0 and ${chunk}")
    else()
      message(STATUS "[${name}] --chunk-frames ${chunk}: the bytes of --chunk-frames 0")
    endif()
  endforeach()
endfunction()

chunked_encode(maxvol)
chunked_encode(green --coords green --solver lsq)
chunked_encode(lawson --solver lawson --reference 3)
chunked_encode(temporal --term previous --reg global --solver rectmaxvol)
# --gltf streams too: its frames go to the glTF sink chunk by chunk
chunked_encode(gltf_glb --gltf ${WORK}/gltf_glb/cages.glb)
chunked_encode(gltf_text --coords green --gltf ${WORK}/gltf_text/cages.gltf)
foreach(f gltf_glb_1/cages.glb gltf_text_1/cages.gltf)
  if(NOT EXISTS ${WORK}/${f})
    message(SEND_ERROR "[gltf_stream] ${f} was not written")
  endif()
endforeach()

run_fail(negative_chunk "--chunk-frames -1: must be >= 0" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2
         --cage ${IN}/cage.obj -o ${WORK}/negative --chunk-frames -1 -q)

set(ENC encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj)
chunked_encode(rotated --term rotated --reg global --mu 0.3)

# --measures: errors skips the per-frame validity only (the same cages);
# none writes the cages and no error figure (null, not 0); none is refused
# where the errors are needed.
run_ok(measures-errors ${ENC} -o ${WORK}/m_errors --measures errors --quiet)
file(READ ${WORK}/m_errors/report.json rep)
string(JSON l2 GET "${rep}" l2_mean)
string(JSON has_validity ERROR_VARIABLE no_validity GET "${rep}" validity)
if(NOT no_validity OR NOT l2 GREATER 0)
  message(SEND_ERROR "[measures-errors] expected errors and no validity: l2 ${l2}, validity ${has_validity}")
endif()
run_ok(measures-none ${ENC} -o ${WORK}/m_none --measures none)
file(READ ${WORK}/m_none/report.json rep)
string(JSON l2type TYPE "${rep}" l2_mean)
if(NOT l2type STREQUAL "NULL" OR NOT LAST_OUT MATCHES "not measured")
  message(SEND_ERROR "[measures-none] l2_mean is ${l2type}, summary:\n${LAST_OUT}")
endif()
run_ok(measures-all ${ENC} -o ${WORK}/m_all --quiet)
file(SHA256 ${WORK}/m_all/cages.pc2 h_all)
file(SHA256 ${WORK}/m_none/cages.pc2 h_none)
if(NOT h_all STREQUAL h_none)
  message(SEND_ERROR "[measures-none] the cages depend on what is measured")
endif()
run_fail(measures-none-pack "--measures errors" ${ENC} -o ${WORK}/m_pack --measures none --pack ${WORK}/m.cager)
