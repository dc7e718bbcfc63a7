# CLI tests of numerically wrong results: cages that do not enclose the mesh,
# small cages under the default regularization, Green vertex-only decodes,
# quality warnings and --strict.
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)


# json_number(var file key...): a number of a JSON file.
function(json_number var file)
  file(READ "${file}" text)
  string(JSON value GET "${text}" ${ARGN})
  set(${var} "${value}" PARENT_SCOPE)
endfunction()

# expect_less(name a b): a < b (if(LESS) compares numbers as doubles, exponents included).
function(expect_less name a b)
  if(NOT a LESS b)
    message(SEND_ERROR "[${name}] expected ${a} < ${b}")
  else()
    message(STATUS "[${name}] ${a} < ${b}")
  endif()
endfunction()

# box_obj(path x0 x1 y0 y1 z0 z1): the outward box [x0, x1] x [y0, y1] x [z0, z1],
# 8 vertices and 12 triangles (vertex 1 + x + 2y + 4z for the corner x, y, z in {0, 1}).
function(box_obj path x0 x1 y0 y1 z0 z1)
  set(v "")
  foreach(z ${z0} ${z1})
    foreach(y ${y0} ${y1})
      foreach(x ${x0} ${x1})
        string(APPEND v "v ${x} ${y} ${z}\n")
      endforeach()
    endforeach()
  endforeach()
  string(APPEND v "f 1 3 4\nf 1 4 2\nf 5 6 8\nf 5 8 7\nf 1 2 6\nf 1 6 5\n"
                  "f 3 7 8\nf 3 8 4\nf 1 5 7\nf 1 7 3\nf 2 4 8\nf 2 8 6\n")
  file(WRITE "${path}" "${v}")
endfunction()

# two_boxes_obj(path a.obj b.obj): the disjoint union of two box_obj files.
function(two_boxes_obj path a b)
  file(READ "${a}" ta)
  file(STRINGS "${b}" lines)
  set(tb "")
  foreach(line IN LISTS lines)
    if(line MATCHES "^f ([0-9]+) ([0-9]+) ([0-9]+)$")
      math(EXPR i "${CMAKE_MATCH_1} + 8")
      math(EXPR j "${CMAKE_MATCH_2} + 8")
      math(EXPR k "${CMAKE_MATCH_3} + 8")
      string(APPEND tb "f ${i} ${j} ${k}\n")
    else()
      string(APPEND tb "${line}\n")
    endif()
  endforeach()
  file(WRITE "${path}" "${ta}${tb}")
endfunction()

run_ok(demo demo -o ${WORK}/demo -q)
set(IN ${WORK}/demo/input)

# A box cage of 8 vertices around the bar (|x|, |y| <= 0.3, |z| <= 1.5) under
# the default spectral regularization (s = 20 >= 8): fitted, not zeroed.
box_obj(${WORK}/box8.obj -0.5 0.5 -0.5 0.5 -1.7 1.7)
run_ok(small_cage encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/box8.obj -o ${WORK}/small -q)
json_number(dirs ${WORK}/small/report.json regularization regularized_directions)
if(NOT dirs EQUAL 0)
  message(SEND_ERROR "[small_cage] ${dirs} directions of an 8-vertex cage regularized")
endif()
# --enclose on the same 8-vertex box: its least-squares cages leave points of
# the bending bar outside; moved, they leave fewer, and the validity measured
# is the moved cages' (report.json enclose and validity agree).
run_ok(enclose encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/box8.obj --solver lsq --enclose
  -o ${WORK}/enclose -q)
json_number(before ${WORK}/enclose/report.json enclose outside_before_max)
json_number(after ${WORK}/enclose/report.json enclose outside_after_max)
json_number(measured ${WORK}/enclose/report.json validity outside_max)
if(before EQUAL 0)
  message(SEND_ERROR "[enclose] the fitted cages leave no point outside: the test would not test")
endif()
expect_less(enclose ${after} ${before})
if(NOT measured EQUAL after)
  message(SEND_ERROR "[enclose] validity counts ${measured} points outside, enclose ${after}")
endif()
run_fail(enclose_margin "enclose-margin" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/box8.obj
  --enclose --enclose-margin -1 -o ${WORK}/enclose_bad -q)

# --untangle on the same box: the frames it makes valid (no crossing pair, no
# point outside) are the ones the validity measures count, and it makes some.
run_ok(untangle encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/box8.obj --solver lsq --untangle
  -o ${WORK}/untangle -q)
json_number(u_before ${WORK}/untangle/report.json untangle frames_invalid_before)
json_number(u_after ${WORK}/untangle/report.json untangle frames_invalid_after)
json_number(u_measured ${WORK}/untangle/report.json validity frames_invalid)
json_number(u_time ${WORK}/untangle/report.json timings_ms untangle)
if(u_before EQUAL 0)
  message(SEND_ERROR "[untangle] every fitted cage is valid: the test would not test")
endif()
expect_less(untangle ${u_after} ${u_before})
if(NOT u_measured EQUAL u_after)
  message(SEND_ERROR "[untangle] validity counts ${u_measured} frames invalid, untangle ${u_after}")
endif()
expect_less(untangle_time 0 ${u_time})
run_fail(untangle_stiffness "untangle-stiffness" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2
  --cage ${WORK}/box8.obj --untangle --untangle-stiffness -1 -o ${WORK}/untangle_bad -q)

# --correct-linf on the same box: the points the 8-vertex cage cannot follow
# get corrected coordinates; max Linf falls, the corrections travel in
# corrections.json (listed in the manifest) and in a version 2 .cager, and
# the decoders apply them (a folder missing the file is refused, never
# decoded without it).
run_ok(correct_plain encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/box8.obj --solver lsq
  --correct-linf 0 -o ${WORK}/correct_plain -q)
if(EXISTS ${WORK}/correct_plain/corrections.json)
  message(SEND_ERROR "[correct_plain] --correct-linf 0 wrote corrections.json")
endif()
# On by default (0.5% of the diagonal), off with --measures none.
run_ok(correct_default encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/box8.obj --solver lsq
  -o ${WORK}/correct_default -q)
json_number(default_linf ${WORK}/correct_default/report.json corrections linf)
json_number(default_points ${WORK}/correct_default/report.json corrections points)
json_number(default_uncorrected ${WORK}/correct_default/report.json corrections uncorrected_linf_max)
if(NOT default_linf EQUAL 0.005 OR NOT EXISTS ${WORK}/correct_default/corrections.json)
  message(SEND_ERROR "[correct_default] corrections linf ${default_linf}, expected 0.005 and corrections.json")
endif()
expect_less(correct_default_points 0 ${default_points})
json_number(default_corrected ${WORK}/correct_default/report.json linf_max)
expect_less(correct_default_uncorrected ${default_corrected} ${default_uncorrected})
run_ok(correct_none encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/box8.obj --solver lsq
  --measures none -o ${WORK}/correct_none -q)
if(EXISTS ${WORK}/correct_none/corrections.json)
  message(SEND_ERROR "[correct_none] --measures none wrote corrections.json")
endif()
run_ok(correct encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/box8.obj --solver lsq
  --correct-linf 0.002 --pack ${WORK}/correct.cager -o ${WORK}/correct)
if(NOT LAST_OUT MATCHES "corrections: the coordinates of [1-9][0-9]* points corrected")
  message(SEND_ERROR "[correct] no corrections line in the summary:\n${LAST_OUT}")
endif()
json_number(plain_linf ${WORK}/correct_plain/report.json linf_max)
json_number(corrected_linf ${WORK}/correct/report.json linf_max)
json_number(corrected_points ${WORK}/correct/report.json corrections points)
json_number(listed ${WORK}/correct/report.json files corrections.json bytes)
expect_less(correct_linf ${corrected_linf} ${plain_linf})
expect_less(correct_points 0 ${corrected_points})
run_ok(correct_info info ${WORK}/correct.cager)
if(NOT LAST_OUT MATCHES "CORR" OR NOT LAST_OUT MATCHES "corrections: the coordinates of ${corrected_points} points")
  message(SEND_ERROR "[correct_info] no CORR section, or not the ${corrected_points} points report.json has:\n${LAST_OUT}")
endif()
run_ok(correct_decode decode --mesh ${IN}/bar.obj --cages ${WORK}/correct/cages.pc2 -o ${WORK}/correct_decoded.pc2)
if(NOT LAST_OUT MATCHES "corrected by")
  message(SEND_ERROR "[correct_decode] the decode does not say it applied the corrections:\n${LAST_OUT}")
endif()
run_ok(correct_unpack unpack ${WORK}/correct.cager -o ${WORK}/correct_unpacked.pc2)
# Cages copied out of the folder have lost their corrections: a
# corrections.json beside them is warned about, --corrections applies it
# (the folder's decode, bit for bit), and in a folder it is refused.
file(MAKE_DIRECTORY ${WORK}/correct_copied)
file(COPY_FILE ${WORK}/correct/cages.pc2 ${WORK}/correct_copied/bar_cages.pc2)
file(COPY_FILE ${WORK}/correct/corrections.json ${WORK}/correct_copied/corrections.json)
run_warns(correct_copied "without coordinate corrections" decode --mesh ${IN}/bar.obj
  --cages ${WORK}/correct_copied/bar_cages.pc2 --cage ${WORK}/box8.obj -o ${WORK}/correct_copied/plain.pc2)
run_ok(correct_given decode --mesh ${IN}/bar.obj --cages ${WORK}/correct_copied/bar_cages.pc2 --cage ${WORK}/box8.obj
  --corrections ${WORK}/correct_copied/corrections.json -o ${WORK}/correct_copied/corrected.pc2)
if(NOT LAST_OUT MATCHES "corrected by")
  message(SEND_ERROR "[correct_given] the decode does not say it applied the corrections:\n${LAST_OUT}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${WORK}/correct_copied/corrected.pc2
  ${WORK}/correct_decoded.pc2 RESULT_VARIABLE differ)
if(differ)
  message(SEND_ERROR "[correct_given] --corrections does not decode what the folder decodes")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${WORK}/correct_copied/plain.pc2
  ${WORK}/correct_decoded.pc2 RESULT_VARIABLE differ)
if(NOT differ)
  message(SEND_ERROR "[correct_copied] the decode without corrections is the corrected one: the test does not test")
endif()
run_fail(correct_given_twice "leave --corrections out" decode --mesh ${IN}/bar.obj --cages ${WORK}/correct/cages.pc2
  --corrections ${WORK}/correct_copied/corrections.json -o ${WORK}/correct_twice.pc2)
# Transfer drives another model with its own coordinates: it says the
# encoded mesh's corrections are not applied to it.
run_ok(correct_transfer transfer --anim ${WORK}/correct.cager --mesh ${IN}/bar.obj -o ${WORK}/correct_transfer.pc2)
if(NOT LAST_OUT MATCHES "coordinate corrections: [^\n]* do not apply to another model")
  message(SEND_ERROR "[correct_transfer] no word of the corrections it leaves out:\n${LAST_OUT}")
endif()
file(REMOVE ${WORK}/correct/corrections.json)
run_fail(correct_missing "corrections.json: missing" decode --mesh ${IN}/bar.obj --cages ${WORK}/correct/cages.pc2
  -o ${WORK}/correct_missing.pc2)
run_fail(correct_bad "correct-linf" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/box8.obj
  --correct-linf -0.5 -o ${WORK}/correct_bad -q)

json_number(l2 ${WORK}/small/report.json l2_mean)
json_number(stretch ${WORK}/small/report.json edge_stretch_max)
# The bar bends: 8 vertices cannot follow it exactly, but the error is a few
# percent of the diagonal, not the 150% of all-zero cages.
expect_less(small_cage_l2 ${l2} 0.1)
if(stretch STREQUAL "null" OR stretch STREQUAL "")
  message(SEND_ERROR "[small_cage] edge stretch is not finite")
endif()

# A cage shorter than the bar (its ends stick out): warned, an error under --strict.
box_obj(${WORK}/shrunk.obj -0.4 0.4 -0.4 0.4 -1.36 1.36)
run_warns(encode_outside "outside" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/shrunk.obj -o ${WORK}/outside -q)
json_number(outside ${WORK}/outside/report.json enclosure points_outside)
if(NOT outside GREATER 0)
  message(SEND_ERROR "[encode_outside] report.json says ${outside} points outside")
endif()
file(READ ${WORK}/outside/report.json report)
string(JSON nwarn LENGTH "${report}" warnings)
if(NOT nwarn GREATER 0)
  message(SEND_ERROR "[encode_outside] no warnings in report.json")
endif()
run_fail(encode_outside_strict "shrunk.obj leaves [0-9]+ of the 852 points of .*bar.obj outside"
  encode --strict --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/shrunk.obj -o ${WORK}/outside_strict -q)
if(EXISTS ${WORK}/outside_strict/report.json)
  message(SEND_ERROR "[encode_outside_strict] wrote a report under --strict")
endif()
run_warns(decode_outside "outside" decode --mesh ${IN}/bar.obj --cage ${WORK}/shrunk.obj
  --cages ${WORK}/outside/cages.pc2 -o ${WORK}/outside/decoded.pc2 -q)
run_fail(decode_outside_strict "outside" decode --strict --mesh ${IN}/bar.obj --cage ${WORK}/shrunk.obj
  --cages ${WORK}/outside/cages.pc2 -o ${WORK}/outside/decoded_strict.pc2 -q)

# A cage 100 units away encloses nothing: an error, whatever --strict.
box_obj(${WORK}/far.obj 99.5 100.5 -0.5 0.5 -1.7 1.7)
run_fail(encode_far "encloses none" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/far.obj -o ${WORK}/far -q)
# (a cages.pc2 outside its encode folder: inside one, the folder's manifest
# refuses another cage first)
file(MAKE_DIRECTORY ${WORK}/loose)
file(COPY ${WORK}/outside/cages.pc2 DESTINATION ${WORK}/loose)
run_fail(decode_far "encloses none" decode --mesh ${IN}/bar.obj --cage ${WORK}/far.obj
  --cages ${WORK}/loose/cages.pc2 -o ${WORK}/far.pc2 -q)

# The rotated term (per-frame targets): runs, says so in report.json, and
# refuses a neighbourhood too small for a rotation.
run_ok(encode_rotated encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj
  --term rotated --reg global --mu 1 -o ${WORK}/rotated -q)
json_number(term ${WORK}/rotated/report.json regularization term)
json_number(neighbours ${WORK}/rotated/report.json regularization term_neighbours)
if(NOT term STREQUAL "rotated" OR NOT neighbours EQUAL 32)
  message(SEND_ERROR "[encode_rotated] report.json says term '${term}', term_neighbours '${neighbours}'")
endif()
run_fail(encode_rotated_k2 "term-neighbours" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2
  --cage ${IN}/cage.obj --term rotated --term-neighbours 2 -o ${WORK}/rotated2 -q)

# transfer: a model entirely outside the reference cage is refused; one
# sticking out of it is warned about.
run_ok(encode_demo encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj -o ${WORK}/enc -q)
box_obj(${WORK}/far_model.obj 99.9 100.1 -0.1 0.1 -0.1 0.1)
run_fail(transfer_far "encloses none" transfer --anim ${WORK}/enc --mesh ${WORK}/far_model.obj -o ${WORK}/t_far.pc2 -q)
box_obj(${WORK}/big_model.obj -0.4 0.4 -0.4 0.4 0 2.0)  # its top sticks out
run_warns(transfer_outside "outside" transfer --anim ${WORK}/enc --mesh ${WORK}/big_model.obj -o ${WORK}/t_big.pc2 -q)
run_fail(transfer_outside_strict "outside" transfer --strict --anim ${WORK}/enc --mesh ${WORK}/big_model.obj -o ${WORK}/t_big2.pc2 -q)
run_ok(transfer_inside transfer --anim ${WORK}/enc --mesh ${IN}/bar.obj -o ${WORK}/t_bar.pc2 -q)

# Green: encode measures what the cage vertices alone rebuild and warns,
# pointing to unknowns.npy; decoding the vertices warns it is the standard
# Green deformation.
run_warns(encode_green "unknowns.npy" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj
  --coords green -o ${WORK}/green -q)
json_number(gv ${WORK}/green/report.json green_vertex_only linf_max)
json_number(gf ${WORK}/green/report.json linf_max)
expect_less(green_vertex_only_is_worse ${gf} ${gv})
# (the vertices alone: a cages.pc2 outside its encode folder, since inside one
# decode reads the folder's unknowns.npy)
file(MAKE_DIRECTORY ${WORK}/loose_green)
file(COPY ${WORK}/green/cages.pc2 DESTINATION ${WORK}/loose_green)
run_warns(decode_green_vertices "standard Green deformation" decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj
  --coords green --cages ${WORK}/loose_green/cages.pc2 -o ${WORK}/green/decoded.pc2 -q)
run_ok(decode_green_unknowns decode --mesh ${IN}/bar.obj --cage ${IN}/cage.obj
  --coords green --cages ${WORK}/green/unknowns.npy -o ${WORK}/green/decoded_unknowns.pc2 -q)

# Real data: the elephant's provided cage leaves points outside and its fit
# is ill-conditioned; warned, an error under --strict.
set(ELE ${DATA}/elephant-gallop)
if(EXISTS ${ELE}/cage.obj)
  run_fail(elephant_strict "cage.obj leaves 43 of the 42321 points" encode --strict --mesh ${ELE}/reference.obj
    --frames ${ELE}/animation.pc2 --cage ${ELE}/cage.obj -o ${WORK}/elephant -q)
else()
  message(STATUS "[elephant_strict] skipped: no ${ELE}")
endif()

# Cage checks that name the file and the cause.
file(READ ${WORK}/box8.obj box8)
file(WRITE ${WORK}/unreferenced.obj "${box8}v 0.5 0.5 1.7\n")  # a duplicate vertex no face uses
run_fail(cage_unreferenced "unreferenced.obj: vertex 8 is used by no face" encode --mesh ${IN}/bar.obj
  --frames ${IN}/bar.pc2 --cage ${WORK}/unreferenced.obj -o ${WORK}/unref -q)
file(WRITE ${WORK}/flat.obj "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n")
run_fail(cage_flat "flat.obj: cage is flat" encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2
  --cage ${WORK}/flat.obj -o ${WORK}/flat -q)
two_boxes_obj(${WORK}/two.obj ${WORK}/box8.obj ${WORK}/far.obj)
run_fail(cage_two_components "two.obj: the cage has 2 components and component 2 .* encloses none"
  encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${WORK}/two.obj -o ${WORK}/two -q)

# `encode --cage auto` and `cage --mesh` build the same cage: the PC2's
# reference frame is the float32 rounding of the OBJ's vertices, and both use
# the OBJ's doubles (on elastic-cow the float32 points give another cage);
# the plain cage without frames or with --cage-no-example, and the cage by
# example (one round) from the same frames.
set(COW ${DATA}/elastic-cow)
if(EXISTS ${COW}/reference.obj)
  run_ok(cage_mesh cage --mesh ${COW}/reference.obj -o ${WORK}/cow_cage.obj -q)
  run_ok(encode_auto encode --mesh ${COW}/reference.obj --frames ${COW}/animation.pc2 --cage auto
    --cage-no-example -o ${WORK}/cow_auto -q)
  run_ok(cage_example cage --mesh ${COW}/reference.obj --frames ${COW}/animation.pc2
    --example-iterations 1 -o ${WORK}/cow_example.obj -q)
  # Where the cow touches itself and the frames pull it apart (docs/benchmarks.md,
  # "Contacts"): 129 pairs in 5 places, none of which the cage passes between.
  json_number(contact_pairs ${WORK}/cow_example.json contacts pairs)
  json_number(contact_regions_0 ${WORK}/cow_example.json contacts regions 0 pairs)
  json_number(contact_inside ${WORK}/cow_example.json contacts inside_cage)
  if(NOT contact_pairs EQUAL 129 OR NOT contact_regions_0 EQUAL 118 OR contact_inside GREATER contact_pairs)
    message(SEND_ERROR "[cage_example_contacts] ${contact_pairs} pairs (118 of them in the first of 5 regions "
      "expected: ${contact_regions_0}), ${contact_inside} inside the cage")
  else()
    message(STATUS "[cage_example_contacts] ${contact_pairs} pairs, ${contact_inside} inside the cage")
  endif()
  run_ok(encode_auto_example encode --mesh ${COW}/reference.obj --frames ${COW}/animation.pc2 --cage auto
    --cage-example-iterations 1 -o ${WORK}/cow_auto_example -q)
  foreach(pair "cow_cage.obj;cow_auto/cage.obj" "cow_example.obj;cow_auto_example/cage.obj")
    list(GET pair 0 first)
    list(GET pair 1 second)
    file(STRINGS ${WORK}/${first} a REGEX "^[vf] ")
    file(STRINGS ${WORK}/${second} b REGEX "^[vf] ")
    if(NOT a STREQUAL b)
      message(SEND_ERROR "[auto_cage_same] ${first} and ${second} are different cages")
    else()
      message(STATUS "[auto_cage_same] ${first} = ${second}")
    endif()
  endforeach()
  json_number(src ${WORK}/cow_auto/report.json reference_points)
  if(NOT src STREQUAL "mesh")
    message(SEND_ERROR "[auto_cage_same] reference_points is '${src}', expected mesh")
  endif()
else()
  message(STATUS "[auto_cage_same] skipped: no ${COW}")
endif()
