# Decoding a chunk of frames at a time: `decode`, `unpack` and `transfer`
# write the same bytes with --chunk-frames 1, 7 and 0 (all at once), to every
# container. Invoked by CTest with -DCAGER=<binary> -DWORK=<scratch dir>
# -DDATA=<shared data>; the real-data case is skipped when DATA is absent.

file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

# Every file of `b` (a file, or a folder of OBJ frames) has the bytes of `a`.
function(same_output name a b)
  if(IS_DIRECTORY ${a})
    file(GLOB fa RELATIVE ${a} ${a}/*)
    file(GLOB fb RELATIVE ${b} ${b}/*)
    list(LENGTH fa na)
    if(NOT fa STREQUAL fb OR na EQUAL 0)
      message(SEND_ERROR "[${name}] ${a} and ${b} hold different files")
      return()
    endif()
    foreach(f ${fa})
      file(SHA256 ${a}/${f} ha)
      file(SHA256 ${b}/${f} hb)
      if(NOT ha STREQUAL hb)
        message(SEND_ERROR "[${name}] ${a}/${f} and ${b}/${f} differ")
        return()
      endif()
    endforeach()
  else()
    file(SHA256 ${a} ha)
    file(SHA256 ${b} hb)
    if(NOT ha STREQUAL hb)
      message(SEND_ERROR "[${name}] ${a} and ${b} differ")
      return()
    endif()
  endif()
  message(STATUS "[${name}] same bytes")
endfunction()

# chunks_agree(name out-extension args...): the command with each chunk size.
function(chunks_agree name ext)
  foreach(chunk 0 1 7)
    run_ok(${name}-chunk-${chunk} ${ARGN} -o ${WORK}/${name}_c${chunk}${ext} --chunk-frames ${chunk} --quiet)
  endforeach()
  foreach(chunk 1 7)
    same_output(${name}-chunk-${chunk} ${WORK}/${name}_c0${ext} ${WORK}/${name}_c${chunk}${ext})
  endforeach()
endfunction()

run_ok(demo demo -o ${WORK}/demo --frames 12 --resolution 16 --quiet)
set(IN ${WORK}/demo/input)
run_ok(encode encode --mesh ${IN}/bar.obj --frames ${IN}/bar.pc2 --cage ${IN}/cage.obj -o ${WORK}/enc
       --pack ${WORK}/bar.cager --quiet)
foreach(ext .pc2 .mdd .glb .gltf _frames)
  chunks_agree(decode${ext} ${ext} decode --mesh ${IN}/bar.obj --cages ${WORK}/enc/cages.pc2)
  chunks_agree(unpack${ext} ${ext} unpack ${WORK}/bar.cager)
endforeach()
chunks_agree(transfer .pc2 transfer --anim ${WORK}/enc --mesh ${IN}/bar.obj)
chunks_agree(transfer-cager .mdd transfer --anim ${WORK}/bar.cager --mesh ${IN}/bar.obj)
run_fail(chunk-negative "chunk-frames" decode --mesh ${IN}/bar.obj --cages ${WORK}/enc/cages.pc2
         -o ${WORK}/bad.pc2 --chunk-frames -1)

if(EXISTS ${DATA}/horse-gallop/animation.pc2)
  set(H ${DATA}/horse-gallop)
  run_ok(horse-encode encode --mesh ${H}/reference.obj --frames ${H}/animation.pc2 --cage ${H}/cage.obj
         -o ${WORK}/horse --quiet)
  chunks_agree(horse-decode .pc2 decode --mesh ${H}/reference.obj --cages ${WORK}/horse/cages.pc2)
else()
  message(STATUS "[horse] skipped: no ${DATA}/horse-gallop")
endif()
