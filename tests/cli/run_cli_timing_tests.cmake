# Honest timings: every command's stages, as written to its JSON report, add up
# to its wall time ("other" is what ran between stages), and no stage of the
# run is left out of the total (packing, the automatic cage, MaxVol in coords).
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

# check_timings(name json-file stage...): the stages are there, and they and
# "other" sum to "total" (to a millisecond).
function(check_timings name path)
  file(READ ${path} report)
  string(JSON n LENGTH "${report}" timings_ms)
  string(JSON total GET "${report}" timings_ms total)
  foreach(stage ${ARGN} other)
    string(JSON value ERROR_VARIABLE err GET "${report}" timings_ms ${stage})
    if(err)
      message(SEND_ERROR "[${name}] timings_ms has no '${stage}' stage")
    endif()
  endforeach()
  # Sum the run's top-level stages (those listed) and other, in whole
  # milliseconds (CMake's math is integer): each truncation loses under 1 ms.
  set(sum_ms 0)
  set(slack 1)
  foreach(stage ${ARGN} other)
    string(JSON value GET "${report}" timings_ms ${stage})
    if(value MATCHES "e-")
      set(value 0)
    endif()
    string(REGEX REPLACE "\\..*" "" value "${value}")
    math(EXPR sum_ms "${sum_ms} + ${value}")
    math(EXPR slack "${slack} + 1")
  endforeach()
  string(REGEX REPLACE "\\..*" "" total_ms "${total}")
  math(EXPR diff "${total_ms} - ${sum_ms}")
  if(diff GREATER slack OR diff LESS -1)
    message(SEND_ERROR "[${name}] stages sum to ${sum_ms} ms, total is ${total_ms} ms")
  else()
    message(STATUS "[${name}] stages add up to the total (${total_ms} ms)")
  endif()
endfunction()

run_ok(demo demo -o ${WORK}/demo --frames 8 --resolution 16 --quiet)
set(IN ${WORK}/demo/input)
run_ok(encode-pack encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj
       -o ${WORK}/enc --pack ${WORK}/enc.cager --quiet)
check_timings(encode-pack ${WORK}/enc/report.json read encode write pack)

run_ok(coords coords --mesh ${IN}/bar.obj --cage ${IN}/cage.obj -o ${WORK}/W.npy --json ${WORK}/coords.json --quiet)
check_timings(coords ${WORK}/coords.json read coordinates "maxvol selection" conditioning write)

execute_process(COMMAND ${CAGER} cage --help RESULT_VARIABLE no_cagegen OUTPUT_QUIET ERROR_QUIET)
if(no_cagegen EQUAL 0)
  run_ok(cage cage --mesh ${IN}/bar.obj --vertices 60 -o ${WORK}/auto.obj --compare ${IN}/cage.obj --quiet)
  check_timings(cage ${WORK}/auto.json read build compare write)
  run_ok(encode-auto encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage auto --cage-vertices 60
         -o ${WORK}/enc_auto --quiet)
  check_timings(encode-auto ${WORK}/enc_auto/report.json read cage encode write)
endif()
