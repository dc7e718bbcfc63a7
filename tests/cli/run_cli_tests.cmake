# Drives the real `cager` binary: the demo, encode/decode on its files, and
# the error path of every kind of bad input (clear message, non-zero exit).
# Invoked by CTest with -DCAGER=<binary> -DWORK=<scratch dir> -DDATA=<shared data>.

file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(failures 0)

include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

run_ok(help --help)
run_ok(encode-help encode --help)
run_ok(demo demo -o ${WORK}/demo --frames 12 --resolution 16)
if(NOT LAST_OUT MATCHES "decoded 12 frames")
  message(SEND_ERROR "[demo] summary missing:\n${LAST_OUT}")
endif()
foreach(f input/bar.obj input/cage.obj input/bar.pc2 encoded/cage.obj encoded/cages.pc2 encoded/report.json decoded.pc2)
  if(NOT EXISTS ${WORK}/demo/${f})
    message(SEND_ERROR "[demo] missing output ${f}")
  endif()
endforeach()
file(READ ${WORK}/demo/encoded/report.json report)
foreach(key frames points cage_vertices unknowns coords solver l2_mean l2_max linf_mean linf_max
        jitter edge_stretch_max edge_stretch_p95 laplacian_ratio_max cond_F cond_FH
        maxvol_iterations timings_ms peak_rss_mb per_frame)
  string(JSON value ERROR_VARIABLE jerr GET "${report}" ${key})
  if(jerr)
    message(SEND_ERROR "[report] missing key ${key}")
  endif()
endforeach()
string(JSON total GET "${report}" timings_ms total)

set(IN ${WORK}/demo/input)
run_ok(encode-lsq encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj
       --solver lsq --reg none -o ${WORK}/lsq --quiet --threads 1)
run_ok(decode decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/lsq/cages.pc2
       -o ${WORK}/decoded.pc2 --quiet)
run_ok(decode-objdir decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/lsq/cages.pc2
       -o ${WORK}/decoded_objs --quiet)
run_ok(encode-objdir encode --mesh ${IN}/bar.obj --frames ${WORK}/decoded_objs --cage ${IN}/cage.obj
       -o ${WORK}/from_objs --quiet)
run_ok(encode-glob encode --mesh ${IN}/bar.obj --frames "${WORK}/decoded_objs/frame_000*.obj" --cage ${IN}/cage.obj
       -o ${WORK}/from_glob --quiet)

# Green coordinates decoded from the cage vertices alone (cages.pc2): the
# standard Green deformation; from unknowns.npy, the encoded face vectors.
# Green coordinates have #V + #T = 314 unknowns: a finer demo has enough points.
run_ok(demo-fine demo -o ${WORK}/demo_fine --frames 6 --resolution 40 --quiet)
set(IN ${WORK}/demo_fine/input)
run_ok(encode-green encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj --coords green
       -o ${WORK}/green --quiet)
# (A cages.pc2 inside its encode folder is decoded from the folder's unknowns.npy: copy it out.)
file(COPY_FILE ${WORK}/green/cages.pc2 ${WORK}/green_vertices.pc2)
run_ok(decode-green-vertices decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/green_vertices.pc2
       --coords green -o ${WORK}/green_from_vertices.pc2)
if(NOT LAST_OUT MATCHES "Green deformation")
  message(SEND_ERROR "[decode-green-vertices] summary does not say the face vectors were recomputed:\n${LAST_OUT}")
endif()
run_ok(decode-green-unknowns decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/green/unknowns.npy
       --coords green -o ${WORK}/green_from_unknowns.pc2 --quiet)

# The spectral study (the paper's Fig. 9): every system, its spectra and gains.
run_ok(spectra spectra --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --frames ${IN}/bar.pc2 --reference 0
       --coords mvc,green,harmonic --hc-resolution 12 -o ${WORK}/spectra --quiet)
foreach(f spectra.json spectra.md spectra.svg gain.svg)
  if(NOT EXISTS ${WORK}/spectra/${f})
    message(SEND_ERROR "[spectra] missing output ${f}")
  endif()
endforeach()
if(EXISTS ${WORK}/spectra/spectra.json)
  file(READ ${WORK}/spectra/spectra.json spectra)
  string(JSON systems LENGTH "${spectra}" systems)
  if(NOT systems EQUAL 3)
    message(SEND_ERROR "[spectra] expected 3 systems, got ${systems}")
  endif()
  math(EXPR last "${systems} - 1")
  foreach(i RANGE ${last})
    string(JSON name GET "${spectra}" systems ${i} coords)
    string(JSON m GET "${spectra}" systems ${i} unknowns)
    string(JSON nF LENGTH "${spectra}" systems ${i} singular_values F)
    string(JSON nH LENGTH "${spectra}" systems ${i} singular_values F_H)
    string(JSON ng LENGTH "${spectra}" systems ${i} gain)
    if(NOT (nF EQUAL m AND nH EQUAL m AND ng EQUAL m))
      message(SEND_ERROR "[spectra] ${name}: ${m} unknowns but ${nF}, ${nH}, ${ng} singular values / gains")
    endif()
    # MaxVol's F_H is better conditioned than the normal equations' F^T F (the paper's Fig. 9).
    string(JSON gain GET "${spectra}" systems ${i} cond_gain_normal)
    if(NOT gain GREATER 1)
      message(SEND_ERROR "[spectra] ${name}: cond(F^T F) / cond(F_H) = ${gain}, expected > 1")
    endif()
  endforeach()
endif()
run_fail(spectra-reference-without-frames "--reference needs --frames" spectra --mesh ${IN}/bar.obj
         --cage ${IN}/cage.obj --reference 2 -o ${WORK}/x)
run_fail(spectra-bad-coords "unknown coordinate system" spectra --mesh ${IN}/bar.obj --cage ${IN}/cage.obj
         --coords mvc,bogus -o ${WORK}/x)
set(IN ${WORK}/demo/input)
run_fail(spectra-too-few-points "points cannot determine" spectra --mesh ${IN}/bar.obj --cage ${IN}/cage.obj
         --coords green -o ${WORK}/spectra_coarse)
# glTF: the cage animation and the rebuilt mesh animation written as morph
# targets, and a glTF animation read back (baked at --fps) as encode's input.
run_ok(encode-gltf encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj
       -o ${WORK}/enc --gltf ${WORK}/cages.glb --pack ${WORK}/bar.cager --quiet)
run_ok(decode-glb decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/enc/cages.pc2
       -o ${WORK}/decoded.glb --quiet)
run_ok(unpack-gltf unpack ${WORK}/bar.cager -o ${WORK}/unpacked.gltf --quiet)
run_ok(transfer-glb transfer --anim ${WORK}/bar.cager --mesh ${IN}/bar.obj -o ${WORK}/transfer.glb --quiet)
foreach(f cages.glb decoded.glb transfer.glb)
  file(READ ${WORK}/${f} magic LIMIT 4 HEX)
  if(NOT magic STREQUAL "676c5446")  # "glTF"
    message(SEND_ERROR "[gltf] ${f} is not a .glb file")
  endif()
endforeach()
file(READ ${WORK}/unpacked.gltf gltf_text)
string(JSON targets ERROR_VARIABLE jerr LENGTH "${gltf_text}" meshes 0 primitives 0 targets)
if(jerr OR NOT targets EQUAL 12)
  message(SEND_ERROR "[gltf] unpacked.gltf: expected 12 morph targets (one per frame), got '${targets}' ${jerr}")
endif()
# The mesh comes with a glTF animation: --mesh is not needed.
run_ok(encode-from-glb encode --frames ${WORK}/decoded.glb --cage ${IN}/cage.obj -o ${WORK}/from_glb --quiet)
run_ok(encode-from-gltf-48fps encode --frames ${WORK}/unpacked.gltf --fps 48 --mesh ${IN}/bar.obj
       --cage ${IN}/cage.obj -o ${WORK}/from_gltf_48 --quiet)
foreach(pair "from_glb;12" "from_gltf_48;23")
  list(GET pair 0 dir)
  list(GET pair 1 expected)
  file(READ ${WORK}/${dir}/report.json r)
  string(JSON frames GET "${r}" frames)
  if(NOT frames EQUAL expected)
    message(SEND_ERROR "[gltf] ${dir}: baked ${frames} frames, expected ${expected}")
  endif()
endforeach()

# Transfer of the reference mesh itself is decoding: the same bytes.
run_ok(unpack-pc2 unpack ${WORK}/bar.cager -o ${WORK}/unpacked.pc2 --mesh-out ${WORK}/bar_ref.obj --quiet)
run_ok(transfer-self transfer --anim ${WORK}/bar.cager --mesh ${WORK}/bar_ref.obj -o ${WORK}/transfer_self.pc2 --quiet)
run_ok(transfer-self-dir transfer --anim ${WORK}/enc --mesh ${IN}/bar.obj -o ${WORK}/transfer_dir.pc2 --quiet)
run_ok(decode-enc decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${WORK}/enc/cages.pc2
       -o ${WORK}/decoded_enc.pc2 --quiet)
foreach(pair "unpacked.pc2;transfer_self.pc2" "decoded_enc.pc2;transfer_dir.pc2")
  list(GET pair 0 a)
  list(GET pair 1 b)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${WORK}/${a} ${WORK}/${b} RESULT_VARIABLE differ)
  if(differ)
    message(SEND_ERROR "[transfer] ${b} differs from ${a}")
  endif()
endforeach()

# Bad inputs: each names the file and fails cleanly.
run_fail(missing-mesh "nope.obj" encode --mesh ${WORK}/nope.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj -o ${WORK}/x)
file(WRITE ${WORK}/bad_number.obj "v 0 0 0\nv 1 0 zero\nv 0 1 0\nf 1 2 3\n")
run_fail(bad-number "bad_number.obj:2" encode --mesh ${WORK}/bad_number.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj -o ${WORK}/x)
file(WRITE ${WORK}/bad_face.obj "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
run_fail(face-out-of-range "bad_face.obj:4" encode --mesh ${WORK}/bad_face.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj -o ${WORK}/x)
file(READ ${IN}/cage.obj cage_text)
string(REGEX REPLACE "\nf [^\n]*\n" "\n" open_cage "${cage_text}")
file(WRITE ${WORK}/open_cage.obj "${open_cage}")
run_fail(open-cage "open_cage.obj.*not closed" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/open_cage.obj -o ${WORK}/x)
execute_process(COMMAND ${CMAKE_COMMAND} -E copy ${IN}/bar.pc2 ${WORK}/truncated.pc2)
execute_process(COMMAND truncate -s 1000 ${WORK}/truncated.pc2)
run_fail(truncated-pc2 "truncated.pc2" encode --mesh ${IN}/bar.obj --frames ${WORK}/truncated.pc2 --cage ${IN}/cage.obj -o ${WORK}/x)
run_fail(count-mismatch "points per frame" encode --mesh ${IN}/cage.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj -o ${WORK}/x)
run_fail(bad-reference "reference" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj --reference 500 -o ${WORK}/x)
run_fail(bad-solver "solver" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj --solver qr -o ${WORK}/x)
run_fail(no-frames "none_.*no file|nothing.*match|not found" encode --mesh ${IN}/bar.obj --frames "${WORK}/none_*.obj" --cage ${IN}/cage.obj -o ${WORK}/x)
run_fail(decode-wrong-cages "rows per frame|unknowns" decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj --cages ${IN}/bar.pc2 -o ${WORK}/x.pc2)

run_fail(gltf-bad-name "gltf.*x.obj|x.obj.*gltf" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj --gltf ${WORK}/x.obj -o ${WORK}/x)
run_fail(mesh-needed "--mesh" encode --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj -o ${WORK}/x)
file(WRITE ${WORK}/bad.gltf "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": 3}")
run_fail(bad-gltf "bad.gltf" encode --frames ${WORK}/bad.gltf --cage ${IN}/cage.obj -o ${WORK}/x)

# Nothing half-written is left behind by the failures above.
file(GLOB leftovers ${WORK}/x* ${WORK}/*.tmp.*)
if(leftovers)
  message(SEND_ERROR "[atomic] failed runs left files: ${leftovers}")
endif()
