# `cager report` without a browser: the page is written, holds what it
# should (its worst error is the encode's Linf max), stays small, and bad
# inputs get clear errors. VIEWER (ON/OFF): whether this build embedded
# three.js; without it every page request must fail naming the package.
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(D ${WORK}/demo)
run_ok(demo demo -o ${D} --quiet)

if(NOT VIEWER)
  run_fail(report_without_three "npm ci --prefix web" report ${D}/encoded -o ${WORK}/r.html)
  run_fail(encode_report_without_three "three" encode --mesh ${D}/input/bar.obj --frames ${D}/input/bar.pc2
           --cage ${D}/input/cage.obj -o ${WORK}/enc --report --quiet)
  if(EXISTS ${WORK}/enc/report.json)
    message(SEND_ERROR "[encode_report_without_three] encoded although the page could not be written")
  endif()
  return()
endif()

run_ok(report report ${D}/encoded -o ${WORK}/r.html)
if(NOT EXISTS ${WORK}/r.html)
  message(SEND_ERROR "[report] no page written")
endif()
file(SIZE ${WORK}/r.html size)
if(size GREATER 10000000)
  message(SEND_ERROR "[report] page of ${size} bytes, over 10 MB")
endif()
file(READ ${WORK}/r.html page)
foreach(part "id=\"cager-data\"" "type=\"importmap\"" "data:text/javascript;base64," "id=\"bin-decoded\""
             "id=\"bin-error\"" "id=\"bin-cage\"")
  string(FIND "${page}" "${part}" at)
  if(at EQUAL -1)
    message(SEND_ERROR "[report] the page has no ${part}")
  endif()
endforeach()
# The page's worst error (float32 decode) is report.json's Linf max x diagonal:
# the page rebuilt the frames encode measured.
function(check_worst name page_file report_file)
  file(READ ${page_file} page)
  string(REGEX MATCH "id=\"cager-data\">[^<]*" data "${page}")
  string(REPLACE "id=\"cager-data\">" "" data "${data}")
  string(JSON error_max GET "${data}" error_max)
  string(JSON diagonal GET "${data}" diagonal)
  file(READ ${report_file} report)
  string(JSON linf_max GET "${report}" linf_max)
  execute_process(COMMAND awk "BEGIN { d = ${error_max} / ${diagonal} - ${linf_max}; if (d < 0) d = -d;
                                      exit !(d <= 1e-3 * ${linf_max} + 1e-6) }" RESULT_VARIABLE same)
  if(NOT same EQUAL 0)
    message(SEND_ERROR "[${name}] the page's worst error ${error_max} / ${diagonal} is not report.json's Linf max ${linf_max}")
  else()
    message(STATUS "[${name}] worst error ${error_max} / ${diagonal} = Linf max ${linf_max}")
  endif()
endfunction()
check_worst(report_worst ${WORK}/r.html ${D}/encoded/report.json)
# A noisy encode: the page adds the same noise again.
run_ok(noisy encode --mesh ${D}/input/bar.obj --frames ${D}/input/bar.pc2 --cage ${D}/input/cage.obj
       -o ${WORK}/noisy --noise 0.002 --report --quiet)
check_worst(report_noisy ${WORK}/noisy/report.html ${WORK}/noisy/report.json)

# encode --report writes OUT/report.html beside the rest.
run_ok(encode_report encode --mesh ${D}/input/bar.obj --frames ${D}/input/bar.pc2 --cage ${D}/input/cage.obj
       -o ${WORK}/enc --report --quiet)
if(NOT EXISTS ${WORK}/enc/report.html)
  message(SEND_ERROR "[encode_report] no ${WORK}/enc/report.html")
endif()

# A .cager file, alone and against its frames.
run_ok(pack encode --mesh ${D}/input/bar.obj --frames ${D}/input/bar.pc2 --cage ${D}/input/cage.obj
       -o ${WORK}/packed --pack ${WORK}/bar.cager --quiet)
run_ok(report_cager report ${WORK}/bar.cager)
if(NOT EXISTS ${WORK}/bar.html)
  message(SEND_ERROR "[report_cager] no ${WORK}/bar.html beside the .cager file")
endif()
run_ok(report_cager_frames report ${WORK}/bar.cager --frames ${D}/input/bar.pc2 -o ${WORK}/bar-frames.html)

run_fail(report_not_input "neither an encode output folder nor a .cager file" report ${D}/input/bar.obj)
run_fail(report_no_report_json "not a `cager encode` output folder" report ${D}/input)
run_fail(report_not_html "must end in .html" report ${D}/encoded -o ${WORK}/r.txt)
run_fail(report_cager_mesh "carries its own mesh" report ${WORK}/bar.cager --mesh ${D}/input/bar.obj)
run_fail(report_cager_frames_mismatch "cages.pc2" report ${WORK}/bar.cager --frames ${WORK}/enc/cages.pc2)
run_fail(report_too_small "cannot hold" report ${D}/encoded -o ${WORK}/tiny.html --max-mb 0.5)
# Inputs that moved since the encode: the error names the field and the option.
file(COPY ${D}/encoded DESTINATION ${WORK}/moved)
file(READ ${WORK}/moved/encoded/report.json moved)
string(REPLACE "bar.obj" "gone.obj" moved "${moved}")
file(WRITE ${WORK}/moved/encoded/report.json "${moved}")
run_fail(report_inputs_moved "inputs.mesh.*give --mesh" report ${WORK}/moved/encoded)

# compare and bench: an index page whose every link is a page on disk.
function(check_index name dir expected_links)
  if(NOT EXISTS ${dir}/index.html)
    message(SEND_ERROR "[${name}] no ${dir}/index.html")
    return()
  endif()
  file(READ ${dir}/index.html index)
  string(REGEX MATCHALL "href=\"[^\"]*\"" links "${index}")
  list(LENGTH links count)
  if(NOT count EQUAL expected_links)
    message(SEND_ERROR "[${name}] ${count} links in index.html, expected ${expected_links}")
  endif()
  foreach(link ${links})
    string(REGEX REPLACE "href=\"([^\"]*)\"" "\\1" target "${link}")
    if(NOT EXISTS ${dir}/${target})
      message(SEND_ERROR "[${name}] index.html links ${target}, which is not there")
    endif()
  endforeach()
  message(STATUS "[${name}] index.html links ${count} pages")
endfunction()
file(MAKE_DIRECTORY ${WORK}/data/bar)
file(COPY_FILE ${D}/input/bar.obj ${WORK}/data/bar/reference.obj)
file(COPY_FILE ${D}/input/bar.pc2 ${WORK}/data/bar/animation.pc2)
file(COPY_FILE ${D}/input/cage.obj ${WORK}/data/bar/cage.obj)
run_ok(bench bench --data ${WORK}/data -o ${WORK}/bench --quiet)
check_index(bench_index ${WORK}/bench 3)
# bench --curve: a row and a chart point per automatic cage size, and the
# peers' rows and lines beside them.
file(WRITE ${WORK}/peers.json [=[{"source": "a test peer", "datasets": {"bar": [
  {"name": "Peer A", "l2_mean": 0.001, "linf_max": 0.01, "bytes": [9000, 4000]}]}}]=])
run_ok(bench_curve bench --data ${WORK}/data --datasets bar --curve 24,40 --peers ${WORK}/peers.json
       -o ${WORK}/curve --quiet)
file(READ ${WORK}/curve/curve.md curve_md)
string(REGEX MATCHALL "\\| cager lsq:none \\| [0-9]+ \\| [0-9]+ \\| [0-9.]+ \\| [0-9.]+ \\|" rows "${curve_md}")
list(LENGTH rows row_count)
if(NOT row_count EQUAL 2 OR NOT curve_md MATCHES "\\| Peer A \\| \\| 9000, 4000 \\| 0.100 \\| 1.00 \\|")
  message(SEND_ERROR "[bench_curve] curve.md lacks the two cager rows or the peer's row:\n${curve_md}")
endif()
foreach(what l2 linf)
  file(READ ${WORK}/curve/curve-bar-${what}.svg chart)
  if(NOT chart MATCHES "Peer A" OR NOT chart MATCHES "<polyline")
    message(SEND_ERROR "[bench_curve] curve-bar-${what}.svg lacks the peer or a line")
  endif()
endforeach()
file(READ ${WORK}/curve/curve.json curve_json)
string(JSON points LENGTH "${curve_json}")
if(NOT points EQUAL 2)
  message(SEND_ERROR "[bench_curve] curve.json has ${points} points, expected 2")
endif()
# A size that cannot be built: its row says "failed", and the command fails
# once every table is written.
run_fail(bench_curve_failed "1 of 2 runs failed" bench --data ${WORK}/data --datasets bar --curve 24,1
         -o ${WORK}/curve_failed --quiet)
file(READ ${WORK}/curve_failed/curve.md failed_md)
if(NOT failed_md MATCHES "\\| cager lsq:none \\| 1 \\(requested\\) \\| \\| failed \\|" OR
   NOT failed_md MATCHES "\\| cager lsq:none \\| [0-9]+ \\| 0 \\| [0-9]+ \\|")
  message(SEND_ERROR "[bench_curve_failed] curve.md lacks the failed row or the one that ran:\n${failed_md}")
endif()
# --curve-correct: each size again with corrected coordinates, on the same
# cage (built once): a row and a series of their own, fewer bytes spent on
# nothing, a lower max Linf.
run_ok(bench_curve_correct bench --data ${WORK}/data --datasets bar --curve 24 --curve-correct 0,0.005
       -o ${WORK}/curve_correct --quiet)
file(READ ${WORK}/curve_correct/curve.md correct_md)
string(REGEX MATCH "\\| cager lsq:none \\| [0-9]+ \\| 0 \\| [0-9]+ \\| [0-9.]+ \\| ([0-9.]+) \\|" plain_row "${correct_md}")
set(plain_linf "${CMAKE_MATCH_1}")
string(REGEX MATCH "\\| cager lsq:none, --correct-linf 0.005 \\| [0-9]+ \\| [1-9][0-9]* \\| [0-9]+ \\| [0-9.]+ \\| ([0-9.]+) \\|"
       corrected_row "${correct_md}")
set(corrected_linf "${CMAKE_MATCH_1}")
if(plain_row STREQUAL "" OR corrected_row STREQUAL "" OR NOT corrected_linf LESS plain_linf)
  message(SEND_ERROR "[bench_curve_correct] curve.md lacks the corrected row, or it is no better:\n${correct_md}")
endif()
file(READ ${WORK}/curve_correct/curve-bar-linf.svg correct_svg)
if(NOT correct_svg MATCHES "--correct-linf 0.005")
  message(SEND_ERROR "[bench_curve_correct] the Linf chart has no corrected series")
endif()
run_fail(bench_curve_alone "--curve runs alone" bench --data ${WORK}/data --curve 24 --compression -o ${WORK}/curve2)
run_ok(compare compare --mesh ${D}/input/bar.obj --frames ${D}/input/bar.pc2 --cage ${D}/input/cage.obj
       --solvers maxvol lsq --regs none spectral -o ${WORK}/compare --quiet)
check_index(compare_index ${WORK}/compare 4)
file(READ ${WORK}/compare/index.html index)
string(FIND "${index}" "<svg" at)
if(at EQUAL -1)
  message(SEND_ERROR "[compare_index] the plots are not in index.html")
endif()
