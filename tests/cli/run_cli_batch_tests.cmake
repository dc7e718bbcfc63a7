# `cager batch`: one encode process per capture folder, two at a time; the
# summary lists every capture; a capture that fails is reported (non-zero
# exit, its log named) without stopping the others; --skip-done resumes;
# options after -- reach every encode. Invoked by CTest with -DCAGER, -DWORK.

file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

run_ok(demo demo -o ${WORK}/demo --frames 8 --resolution 16 --quiet)
set(IN ${WORK}/demo/input)
foreach(c a b c)
  file(MAKE_DIRECTORY ${WORK}/captures/${c})
  file(COPY_FILE ${IN}/bar.obj ${WORK}/captures/${c}/reference.obj)
  file(COPY_FILE ${IN}/bar.pc2 ${WORK}/captures/${c}/animation.pc2)
  file(COPY_FILE ${IN}/cage.obj ${WORK}/captures/${c}/cage.obj)
endforeach()

run_ok(batch batch ${WORK}/captures -o ${WORK}/out -j 2 -- --solver lsq --reg none)
foreach(c a b c)
  if(NOT EXISTS ${WORK}/out/${c}/report.json OR NOT EXISTS ${WORK}/out/${c}/cages.pc2)
    message(SEND_ERROR "[batch-outputs] ${c}: no report.json or cages.pc2")
  endif()
  file(READ ${WORK}/out/${c}/report.json rep)
  string(JSON solver GET "${rep}" solver)
  if(NOT solver STREQUAL "lsq")
    message(SEND_ERROR "[batch-args] ${c}: the options after -- did not reach the encode (solver ${solver})")
  endif()
endforeach()
file(READ ${WORK}/out/batch.json summary)
string(JSON n LENGTH "${summary}")
if(NOT n EQUAL 3)
  message(SEND_ERROR "[batch-summary] batch.json lists ${n} captures, expected 3")
endif()
# The same encode alone gives the same cages.
run_ok(single encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj --solver lsq --reg none
       -o ${WORK}/single --quiet)
file(SHA256 ${WORK}/single/cages.pc2 h1)
file(SHA256 ${WORK}/out/b/cages.pc2 h2)
if(NOT h1 STREQUAL h2)
  message(SEND_ERROR "[batch-same] batch's cages.pc2 differs from a lone encode's")
endif()

# A broken capture fails alone: the others are encoded, the exit is non-zero
# and the message names it and its log.
file(WRITE ${WORK}/captures/b/animation.pc2 "not a point cache")
file(REMOVE_RECURSE ${WORK}/out2)
run_fail(batch-one-fails "1 of 3 encodes failed: b" batch ${WORK}/captures -o ${WORK}/out2 -j 2)
if(NOT EXISTS ${WORK}/out2/a/report.json OR NOT EXISTS ${WORK}/out2/c/report.json)
  message(SEND_ERROR "[batch-others] a failing capture stopped the others")
endif()
if(NOT EXISTS ${WORK}/out2/b.log)
  message(SEND_ERROR "[batch-log] no log for the failed capture")
endif()
# --skip-done: done captures are not run again (a's report is untouched).
file(TIMESTAMP ${WORK}/out2/a/report.json t1 "%s")
file(COPY_FILE ${IN}/bar.pc2 ${WORK}/captures/b/animation.pc2)
run_ok(batch-resume batch ${WORK}/captures -o ${WORK}/out2 --skip-done)
if(NOT LAST_OUT MATCHES "a already done")
  message(SEND_ERROR "[batch-resume] a was not skipped:\n${LAST_OUT}")
endif()
if(NOT EXISTS ${WORK}/out2/b/report.json)
  message(SEND_ERROR "[batch-resume] b was not encoded on resume")
endif()

run_fail(batch-empty "holds no capture" batch ${WORK}/demo -o ${WORK}/out3)
run_fail(batch-missing "not a directory" batch ${WORK}/nothing -o ${WORK}/out3)

# {name} and {out} in the options: one .cager per capture.
run_ok(batch-pack batch ${WORK}/captures -o ${WORK}/out4 --datasets a,c -- --pack "{out}/{name}.cager")
foreach(c a c)
  if(NOT EXISTS ${WORK}/out4/${c}/${c}.cager)
    message(SEND_ERROR "[batch-pack] no ${WORK}/out4/${c}/${c}.cager")
  endif()
endforeach()
