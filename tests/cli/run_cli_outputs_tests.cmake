# The CLI's outputs and the encode folder: output sets replaced all at once or
# not at all, refused output formats, the timing of point caches kept, the
# encode folder's manifest checked by decode and transfer, stale temporaries
# of killed runs removed. Invoked by CTest with -DCAGER, -DWORK, -DDATA.

file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

run_ok(demo demo -o ${WORK}/demo --frames 12 --resolution 16 --quiet)
run_ok(demo6 demo -o ${WORK}/demo6 --frames 6 --resolution 16 --quiet)
set(IN ${WORK}/demo/input)
set(ENCODE encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj --quiet)
file(WRITE ${WORK}/afile "a file, not a folder\n")

function(expect_same name a b)
  file(SHA256 ${a} ha)
  file(SHA256 ${b} hb)
  if(NOT ha STREQUAL hb)
    message(SEND_ERROR "[${name}] ${a} was replaced")
  endif()
endfunction()

# --- Output sets: nothing replaced when any output of the set fails. ---
run_ok(encode ${ENCODE} -o ${WORK}/enc)
file(COPY ${WORK}/enc DESTINATION ${WORK}/enc_before)
run_fail(pack-unwritable "afile" ${ENCODE} --solver lsq --reg none -o ${WORK}/enc --pack ${WORK}/afile/x.cager)
run_fail(gltf-unwritable "afile" ${ENCODE} --solver lsq --reg none -o ${WORK}/enc --gltf ${WORK}/afile/x.glb)
run_fail(pack-bad-name "--pack.*cager" ${ENCODE} --solver lsq --reg none -o ${WORK}/enc --pack ${WORK}/x.zip)
foreach(f cage.obj cages.pc2 report.json)
  expect_same(set-kept-${f} ${WORK}/enc/${f} ${WORK}/enc_before/enc/${f})
endforeach()
# An unwritable output folder is refused before the work (no stage runs).
execute_process(COMMAND ${CAGER} encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj
                -o ${WORK}/afile/enc RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "afile" OR err MATCHES "done")
  message(SEND_ERROR "[out-unwritable] expected a refusal before any stage:\n${err}")
endif()
# No staging folder or temporary is left behind.
file(GLOB leftovers ${WORK}/enc/*.tmp.* ${WORK}/enc/.cager*)
if(leftovers)
  message(SEND_ERROR "[set-clean] temporaries left: ${leftovers}")
endif()

run_ok(encode-pack ${ENCODE} -o ${WORK}/encp --pack ${WORK}/bar.cager)
run_ok(unpack unpack ${WORK}/bar.cager -o ${WORK}/unpacked.pc2 --quiet)
file(COPY_FILE ${WORK}/unpacked.pc2 ${WORK}/unpacked_before.pc2)
file(WRITE ${WORK}/unpacked.pc2 "not the unpacked frames\n")
file(COPY_FILE ${WORK}/unpacked.pc2 ${WORK}/unpacked_marker)
run_fail(unpack-mesh-out-unwritable "afile" unpack ${WORK}/bar.cager -o ${WORK}/unpacked.pc2 --mesh-out ${WORK}/afile/ref.obj)
expect_same(unpack-kept ${WORK}/unpacked.pc2 ${WORK}/unpacked_marker)
run_fail(unpack-mesh-out-name "mesh-out.*obj" unpack ${WORK}/bar.cager -o ${WORK}/unpacked.pc2 --mesh-out ${WORK}/ref.ply)

# A folder of OBJ frames is replaced whole: no frame of an earlier, longer run stays.
run_ok(decode-objs decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/enc/cages.pc2 -o ${WORK}/objs --quiet)
set(IN6 ${WORK}/demo6/input)
run_ok(encode6 encode --mesh ${IN6}/bar.obj --frames ${IN6}/bar.pc2 --cage ${IN6}/cage.obj -o ${WORK}/enc6 --quiet)
run_ok(decode-objs-shorter decode --mesh ${IN6}/bar.obj --cage ${IN6}/cage.obj --cages ${WORK}/enc6/cages.pc2 -o ${WORK}/objs --quiet)
file(GLOB frames ${WORK}/objs/*)
list(LENGTH frames n)
if(NOT n EQUAL 6)
  message(SEND_ERROR "[objs-swapped] expected the 6 new frames alone, found ${n}: ${frames}")
endif()

# --- Output formats: an unknown extension is refused, not a folder of OBJ frames. ---
foreach(ext abc fbx usd npy)
  run_fail(decode-${ext} "supported: \\.pc2, \\.mdd, \\.gltf" decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/enc/cages.pc2
           -o ${WORK}/anim.${ext})
  if(EXISTS ${WORK}/anim.${ext})
    message(SEND_ERROR "[decode-${ext}] wrote ${WORK}/anim.${ext}")
  endif()
endforeach()
run_fail(transfer-abc "anim\\.abc.*supported" transfer --anim ${WORK}/enc --mesh ${IN}/bar.obj -o ${WORK}/anim.abc)
run_fail(unpack-fbx "anim\\.fbx.*supported" unpack ${WORK}/bar.cager -o ${WORK}/anim.fbx)
run_ok(decode-slash decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/enc/cages.pc2 -o ${WORK}/frames.v2/ --quiet)
if(NOT EXISTS ${WORK}/frames.v2/frame_0011.obj)
  message(SEND_ERROR "[decode-slash] no OBJ frames in frames.v2/")
endif()
file(MAKE_DIRECTORY ${WORK}/existing.d)
run_ok(decode-existing-dir decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/enc/cages.pc2 -o ${WORK}/existing.d --quiet)
if(NOT EXISTS ${WORK}/existing.d/frame_0011.obj)
  message(SEND_ERROR "[decode-existing-dir] no OBJ frames in existing.d")
endif()

# --- Timing: a PC2 with start frame 5 and a sample every 2 scene frames (12 fps). ---
execute_process(COMMAND bash -c "{ head -c 20 '${IN}/bar.pc2'; printf '\\x00\\x00\\xa0\\x40\\x00\\x00\\x00\\x40'; tail -c +29 '${IN}/bar.pc2'; } > '${WORK}/bar12.pc2'")
function(expect_pc2_timing name file)
  file(READ ${file} h OFFSET 20 LIMIT 8 HEX)
  if(NOT h STREQUAL "0000a04000000040")
    message(SEND_ERROR "[${name}] ${file}: start frame and sample rate are ${h}, expected 0000a040 00000040 (5, 2)")
  endif()
endfunction()
run_ok(encode-12fps encode --mesh ${IN}/bar.obj --frames ${WORK}/bar12.pc2 --cage ${IN}/cage.obj -o ${WORK}/enc12
       --gltf ${WORK}/cages12.gltf --quiet)
expect_pc2_timing(encode-12fps ${WORK}/enc12/cages.pc2)
run_ok(decode-12fps decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/enc12/cages.pc2 -o ${WORK}/dec12.pc2 --quiet)
expect_pc2_timing(decode-12fps ${WORK}/dec12.pc2)
run_ok(transfer-12fps transfer --anim ${WORK}/enc12 --mesh ${IN}/bar.obj -o ${WORK}/tr12.pc2 --quiet)
expect_pc2_timing(transfer-12fps ${WORK}/tr12.pc2)
# MDD: frame t at (5 + t) / 12 s; the first time, 5/12, is float32 0x3ed55555 (big-endian).
run_ok(decode-12fps-mdd decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/enc12/cages.pc2 -o ${WORK}/dec12.mdd --quiet)
file(READ ${WORK}/dec12.mdd t0 OFFSET 8 LIMIT 4 HEX)
if(NOT t0 STREQUAL "3ed55555")
  message(SEND_ERROR "[decode-12fps-mdd] first frame time is ${t0}, expected 3ed55555 (5/12 s)")
endif()
# glTF: the last key of the weights animation at (5 + 11) / 12 s.
file(READ ${WORK}/cages12.gltf gltf)
string(JSON tmax GET "${gltf}" accessors 0 max 0)
if(NOT tmax MATCHES "^1\\.333")
  string(JSON nacc LENGTH "${gltf}" accessors)
  set(found OFF)
  math(EXPR last "${nacc} - 1")
  foreach(i RANGE ${last})
    string(JSON mx ERROR_VARIABLE e GET "${gltf}" accessors ${i} max 0)
    if(mx MATCHES "^1\\.333")
      set(found ON)
    endif()
  endforeach()
  if(NOT found)
    message(SEND_ERROR "[encode-12fps-gltf] no key at 16/12 s in ${WORK}/cages12.gltf")
  endif()
endif()

# --- The encode folder's manifest: decode and transfer refuse what does not match. ---
set(DECODE decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj)
run_fail(decode-coords-differ "--coords harmonic.*report\\.json.*coords.*mvc" ${DECODE} --cages ${WORK}/enc/cages.pc2
         --coords harmonic -o ${WORK}/x.pc2)
run_ok(decode-coords-default decode --mesh ${IN}/bar.obj --cages ${WORK}/enc/cages.pc2 -o ${WORK}/x.pc2 --quiet)
# Green: the folder's cages.pc2 is decoded from its unknowns.npy (the fitted face vectors).
run_ok(demo-fine demo -o ${WORK}/demo_fine --frames 6 --resolution 40 --quiet)
set(INF ${WORK}/demo_fine/input)
run_ok(encode-green encode --mesh ${INF}/bar.obj --frames ${INF}/bar.pc2 --cage ${INF}/cage.obj --coords green
       -o ${WORK}/green --quiet)
run_ok(decode-green-folder decode --mesh ${INF}/bar.obj --cage ${INF}/cage.obj --cages ${WORK}/green/cages.pc2
       --coords green -o ${WORK}/green.pc2)
if(NOT LAST_OUT MATCHES "unknowns\\.npy: the fitted face vectors")
  message(SEND_ERROR "[decode-green-folder] not decoded from the folder's unknowns.npy:\n${LAST_OUT}")
endif()
# A stale unknowns.npy (here a Green run's, in an MVC folder) is named, not used.
file(COPY ${WORK}/enc/ DESTINATION ${WORK}/stale)
file(COPY_FILE ${WORK}/green/unknowns.npy ${WORK}/stale/unknowns.npy)
run_fail(transfer-stale-unknowns "stale/unknowns\\.npy: not written by the run" transfer --anim ${WORK}/stale
         --mesh ${IN}/bar.obj -o ${WORK}/x.pc2)
run_fail(decode-stale-unknowns "stale/unknowns\\.npy: not written by the run" ${DECODE} --cages ${WORK}/stale/cages.pc2
         -o ${WORK}/x.pc2)
# Encoding MVC into a Green folder removes the unknowns.npy it no longer matches.
file(COPY ${WORK}/green/ DESTINATION ${WORK}/regreen)
run_ok(encode-over-green encode --mesh ${INF}/bar.obj --frames ${INF}/bar.pc2 --cage ${INF}/cage.obj -o ${WORK}/regreen --quiet)
if(EXISTS ${WORK}/regreen/unknowns.npy)
  message(SEND_ERROR "[encode-over-green] the Green run's unknowns.npy was left beside the MVC encode")
endif()
# A cage.obj changed since the encode; a --cage other than the encode's.
file(COPY ${WORK}/enc/ DESTINATION ${WORK}/edited)
file(APPEND ${WORK}/edited/cage.obj "v 0 0 0\n")
run_fail(transfer-edited-cage "edited/cage\\.obj: not the file.*files\\.cage\\.obj" transfer --anim ${WORK}/edited
         --mesh ${IN}/bar.obj -o ${WORK}/x.pc2)
execute_process(COMMAND bash -c "sed '0,/^v /s/^v [^ ]*/v 0.37/' '${IN}/cage.obj' > '${WORK}/moved_cage.obj'")
run_fail(decode-other-cage "moved_cage\\.obj: vertex 0.*enc/cage\\.obj" decode --mesh ${IN}/bar.obj
         --cage ${WORK}/moved_cage.obj --cages ${WORK}/enc/cages.pc2 -o ${WORK}/x.pc2)
# A malformed field of report.json is named (not an internal error).
file(COPY ${WORK}/enc/ DESTINATION ${WORK}/badreport)
file(READ ${WORK}/badreport/report.json report)
string(JSON report SET "${report}" coords 5)
file(WRITE ${WORK}/badreport/report.json "${report}")
run_fail(transfer-coords-not-string "badreport/report\\.json: field `coords` must be a string" transfer
         --anim ${WORK}/badreport --mesh ${IN}/bar.obj -o ${WORK}/x.pc2)

# --- Temporaries of a killed run: removed by the next run writing there, only
# when their process is dead and their name is exactly ours. ---
execute_process(COMMAND sh -c "echo $$" OUTPUT_VARIABLE dead OUTPUT_STRIP_TRAILING_WHITESPACE)
file(WRITE ${WORK}/enc/cages.pc2.tmp.${dead} "partial")
file(WRITE ${WORK}/enc/.cager.tmp.${dead}/cage.obj "partial")
file(WRITE ${WORK}/enc/report.json.tmp.1 "a live process's")     # pid 1 is alive
file(WRITE ${WORK}/enc/notes.tmp.txt "not ours")
file(WRITE ${WORK}/objs/frame_0002.obj.tmp.${dead} "partial")
run_ok(encode-sweeps ${ENCODE} -o ${WORK}/enc)
run_ok(decode-sweeps ${DECODE} --cages ${WORK}/enc/cages.pc2 -o ${WORK}/objs --quiet)
foreach(f enc/cages.pc2.tmp.${dead} enc/.cager.tmp.${dead} objs/frame_0002.obj.tmp.${dead})
  if(EXISTS ${WORK}/${f})
    message(SEND_ERROR "[sweep] stale temporary ${f} left")
  endif()
endforeach()
foreach(f enc/report.json.tmp.1 enc/notes.tmp.txt)
  if(NOT EXISTS ${WORK}/${f})
    message(SEND_ERROR "[sweep] ${f} removed, but it is not a dead run's temporary")
  endif()
endforeach()
# A run killed midway leaves its previous outputs intact and its temporaries
# to the next run.
file(COPY_FILE ${WORK}/enc/cages.pc2 ${WORK}/cages_before_kill.pc2)
execute_process(COMMAND bash -c "'${CAGER}' encode --mesh '${INF}/bar.obj' --frames '${INF}/bar.pc2' --cage '${INF}/cage.obj' \
                --coords harmonic --hc-resolution 64 -o '${WORK}/enc' --quiet & pid=$!; sleep 0.3; kill -KILL $pid; wait $pid")
expect_same(killed-kept ${WORK}/enc/cages.pc2 ${WORK}/cages_before_kill.pc2)
run_ok(after-kill ${ENCODE} -o ${WORK}/enc)
file(GLOB leftovers ${WORK}/enc/*.tmp.[0-9]* ${WORK}/enc/.cager*)
list(REMOVE_ITEM leftovers ${WORK}/enc/report.json.tmp.1)
if(leftovers)
  message(SEND_ERROR "[after-kill] temporaries left: ${leftovers}")
endif()

# --- Errors name the file (or option) and what was expected. ---
file(WRITE ${WORK}/empty.obj "")
file(WRITE ${WORK}/tri.obj "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
file(READ ${IN}/cage.obj cage_text)
file(WRITE ${WORK}/cage_unused.obj "${cage_text}v 0.01 0.01 0.01\n")
run_ok(weights coords --mesh ${IN}/bar.obj --cage ${IN}/cage.obj -o ${WORK}/w.npy --quiet)
run_ok(weights-fine coords --mesh ${INF}/bar.obj --cage ${IN}/cage.obj -o ${WORK}/w_fine.npy --quiet)
execute_process(COMMAND bash -c "cp '${WORK}/w.npy' '${WORK}/w_nan.npy'; hl=$(od -An -tu2 -j8 -N2 '${WORK}/w.npy'); \
printf '\\x00\\x00\\x00\\x00\\x00\\x00\\xf8\\x7f' | dd of='${WORK}/w_nan.npy' bs=1 seek=$((10 + hl + 56)) conv=notrunc status=none")
run_ok(encode-weights ${ENCODE} --coords ${WORK}/w.npy -o ${WORK}/enc_w)
run_fail(encode-weights-shape "w_fine\\.npy: the weights are 852 by 106, expected 138 by 106" ${ENCODE}
         --coords ${WORK}/w_fine.npy -o ${WORK}/x)
run_fail(encode-weights-nan "w_nan\\.npy: the weights have a NaN or infinite entry \\(row 0, column 7\\)" ${ENCODE}
         --coords ${WORK}/w_nan.npy -o ${WORK}/x)
run_fail(decode-weights-shape "w_fine\\.npy: the weights are 852 by 106" decode --mesh ${IN}/bar.obj
         --cages ${WORK}/enc_w/cages.pc2 --coords ${WORK}/w_fine.npy -o ${WORK}/x.pc2)
run_fail(decode-weights-nan "w_nan\\.npy: the weights have a NaN" decode --mesh ${IN}/bar.obj
         --cages ${WORK}/enc_w/cages.pc2 --coords ${WORK}/w_nan.npy -o ${WORK}/x.pc2)
# (once a rank-deficient fit; the cage check now names the vertex first)
run_fail(encode-unused-vertex "cage_unused\\.obj: vertex [0-9]+ is used by no face" encode --mesh ${IN}/bar.obj
         --frames ${IN}/bar.pc2 --cage ${WORK}/cage_unused.obj -o ${WORK}/x)
run_fail(encode-few-points "tri\\.obj: 3 points, fewer than the 106 unknowns" encode --mesh ${WORK}/tri.obj
         --frames ${WORK}/tri.obj --cage ${IN}/cage.obj -o ${WORK}/x)
run_fail(coords-few-points "tri\\.obj: 3 points, fewer than the 106 unknowns" coords --mesh ${WORK}/tri.obj
         --cage ${IN}/cage.obj -o ${WORK}/x.npy)
run_fail(decode-empty-mesh "empty\\.obj: the mesh has no vertices" decode --mesh ${WORK}/empty.obj
         --cages ${WORK}/enc/cages.pc2 -o ${WORK}/x.pc2)
run_fail(transfer-empty-mesh "empty\\.obj: the mesh has no vertices" transfer --anim ${WORK}/enc
         --mesh ${WORK}/empty.obj -o ${WORK}/x.pc2)
run_fail(coords-empty-mesh "empty\\.obj: the mesh has no vertices" coords --mesh ${WORK}/empty.obj
         --cage ${IN}/cage.obj -o ${WORK}/x.npy)
run_fail(encode-empty-mesh "empty\\.obj: the mesh has no vertices" encode --mesh ${WORK}/empty.obj
         --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj -o ${WORK}/x)
run_fail(encode-bad-coords "--coords bogus: unknown coordinate system" ${ENCODE} --coords bogus -o ${WORK}/x)
run_fail(encode-bad-lambda "--lambda 7: must be in \\[0, 1\\]" ${ENCODE} --lambda 7 -o ${WORK}/x)
run_fail(encode-bad-hc "--hc-resolution 2: must be in \\[4, 4096\\]" ${ENCODE} --coords harmonic --hc-resolution 2
         -o ${WORK}/x)
run_fail(encode-term-nan "--term .*w_nan\\.npy: the term matrix D has NaN" ${ENCODE} --term ${WORK}/w_nan.npy -o ${WORK}/x)
run_fail(encode-bad-noise "--noise -1: must be finite and >= 0" ${ENCODE} --noise -1 -o ${WORK}/x)
run_fail(encode-bad-spectrum "--spectrum -3: must be >= 0" ${ENCODE} --spectrum -3 -o ${WORK}/x)
run_fail(encode-bad-rows "--rows -3: must be >= 0" ${ENCODE} --solver rectmaxvol --rows -3 -o ${WORK}/x)
run_fail(spectra-few-points "tri\\.obj: 3 points cannot determine the 106 unknowns" spectra --mesh ${WORK}/tri.obj
         --cage ${IN}/cage.obj -o ${WORK}/x)
run_fail(coords-bad-name "-o .*x\\.txt: the weights are written as NumPy" coords --mesh ${IN}/bar.obj
         --cage ${IN}/cage.obj -o ${WORK}/x.txt)
run_fail(coords-json-unwritable "afile" coords --mesh ${IN}/bar.obj --cage ${IN}/cage.obj -o ${WORK}/w.npy
         --json ${WORK}/afile/w.json)
run_fail(demo-frames-zero "--frames: must be a positive number, got 0" demo -o ${WORK}/x --frames 0)
execute_process(COMMAND ${CAGER} cage --help RESULT_VARIABLE has_cage OUTPUT_QUIET ERROR_QUIET)
if(has_cage EQUAL 0)
  run_fail(cage-empty-mesh "empty\\.obj: the mesh has no vertices" cage --mesh ${WORK}/empty.obj -o ${WORK}/x.obj)
  run_fail(cage-bad-name "-o .*x\\.ply: the mesh is written as OBJ" cage --mesh ${IN}/bar.obj -o ${WORK}/x.ply)
  run_fail(cage-vertices-zero "--vertices: must be a positive number, got 0" cage --mesh ${IN}/bar.obj
           --vertices 0 -o ${WORK}/x.obj)
endif()

# --- MDD frame times that are not even steps survive encode, decode and transfer. ---
# dec12.mdd has frame t at (5 + t) / 12 s; frame 3 is moved to 2 s (float32 0x40000000).
execute_process(COMMAND bash -c "cp '${WORK}/dec12.mdd' '${WORK}/uneven.mdd'; printf '\\x40\\x00\\x00\\x00' | \
dd of='${WORK}/uneven.mdd' bs=1 seek=20 conv=notrunc status=none")
run_ok(encode-uneven-mdd encode --mesh ${IN}/bar.obj --frames ${WORK}/uneven.mdd --cage ${IN}/cage.obj -o ${WORK}/enc_mdd --quiet)
run_ok(decode-uneven-mdd ${DECODE} --cages ${WORK}/enc_mdd/cages.pc2 -o ${WORK}/uneven_dec.mdd --quiet)
run_ok(transfer-uneven-mdd transfer --anim ${WORK}/enc_mdd --mesh ${IN}/bar.obj -o ${WORK}/uneven_tr.mdd --quiet)
foreach(f uneven_dec.mdd uneven_tr.mdd)
  file(READ ${WORK}/${f} t OFFSET 8 LIMIT 16 HEX)
  if(NOT t STREQUAL "3ed555553f0000003f15555540000000")
    message(SEND_ERROR "[uneven-mdd] ${f}: frame times ${t}, expected 5/12, 6/12, 7/12 and 2 s")
  endif()
endforeach()

# A report without a manifest (an older cager) is read with a warning: an error under --strict.
file(COPY ${WORK}/enc/ DESTINATION ${WORK}/legacy)
file(READ ${WORK}/legacy/report.json report)
string(JSON report REMOVE "${report}" format_version)
string(JSON report REMOVE "${report}" files)
file(WRITE ${WORK}/legacy/report.json "${report}")
run_ok(decode-legacy decode --mesh ${IN}/bar.obj --cages ${WORK}/legacy/cages.pc2 -o ${WORK}/x.pc2 --quiet)
run_fail(decode-legacy-strict "legacy/report\\.json has no file manifest" decode --mesh ${IN}/bar.obj
         --cages ${WORK}/legacy/cages.pc2 -o ${WORK}/x.pc2 --strict)

# A decode into a folder of OBJ frames killed at any point leaves the old
# frames or the new ones, never a mix.
run_ok(objs-old ${DECODE} --cages ${WORK}/enc/cages.pc2 -o ${WORK}/objs_kill --quiet)
run_ok(objs-new decode --mesh ${IN6}/bar.obj --cage ${IN6}/cage.obj --cages ${WORK}/enc6/cages.pc2 -o ${WORK}/objs_new --quiet)
file(SHA256 ${WORK}/objs_kill/frame_0005.obj old_hash)
file(SHA256 ${WORK}/objs_new/frame_0005.obj new_hash)
if(old_hash STREQUAL new_hash)
  message(SEND_ERROR "[objs-kill] the two runs' frame 5 should differ")
endif()
foreach(delay 0.02 0.05 0.1)
  execute_process(COMMAND bash -c "'${CAGER}' decode --mesh '${IN6}/bar.obj' --cage '${IN6}/cage.obj' \\
                  --cages '${WORK}/enc6/cages.pc2' -o '${WORK}/objs_kill' --quiet & pid=$!; sleep ${delay}; \\
                  kill -KILL $pid 2>/dev/null; wait $pid")
  file(GLOB frames ${WORK}/objs_kill/*.obj)
  list(LENGTH frames n)
  file(SHA256 ${WORK}/objs_kill/frame_0005.obj h)
  if(NOT ((n EQUAL 12 AND h STREQUAL old_hash) OR (n EQUAL 6 AND h STREQUAL new_hash)))
    message(SEND_ERROR "[objs-killed-${delay}] ${n} frames, frame 5 neither all old nor all new")
  endif()
endforeach()
