# Inputs that are not regular files: every reader must refuse them at once
# (a stream reads /dev/zero until memory runs out, and opening a FIFO waits
# for a writer that never comes), with one clear line and a non-zero exit.
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

# run_fail with a time limit: a reader that blocks or reads without end is a
# failure here, not a hung test.
function(run_fail_within name expect seconds)
  execute_process(COMMAND ${CAGER} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                  TIMEOUT ${seconds})
  if(rc MATCHES "timeout")
    message(SEND_ERROR "[${name}] still running after ${seconds} s (reading without end?)")
  elseif(rc EQUAL 0)
    message(SEND_ERROR "[${name}] expected failure, got success\n${out}")
  elseif(NOT err MATCHES "${expect}")
    message(SEND_ERROR "[${name}] error does not mention '${expect}':\n${err}")
  else()
    message(STATUS "[${name}] rejected: ${err}")
  endif()
endfunction()

file(WRITE ${WORK}/tet.obj "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
execute_process(COMMAND mkfifo ${WORK}/pipe.cager ${WORK}/pipe.glb RESULT_VARIABLE fifo_rc)
if(NOT fifo_rc EQUAL 0)
  message(FATAL_ERROR "mkfifo failed: ${fifo_rc}")
endif()

run_ok(demo demo -o ${WORK}/demo --quiet)

# (pipe.glb sends the mesh to the glTF reader, the others to the OBJ reader)
foreach(input /dev/zero ${WORK}/pipe.cager ${WORK}/pipe.glb)
  get_filename_component(tag ${input} NAME)
  string(REPLACE "." "_" tag ${tag})
  run_fail_within(info_${tag} "${input}: not a regular file" 30 info ${input})
  run_fail_within(unpack_${tag} "${input}: not a regular file" 30 unpack ${input} -o ${WORK}/out.pc2 --quiet)
  run_fail_within(transfer_${tag} "${input}: not a regular file" 30
                  transfer --anim ${input} --mesh ${WORK}/tet.obj -o ${WORK}/out.pc2 --quiet)
  run_fail_within(transfer_mesh_${tag} "${input}: not a regular file" 30
                  transfer --anim ${WORK}/demo/encoded --mesh ${input} -o ${WORK}/out.pc2 --quiet)
endforeach()
if(EXISTS ${WORK}/out.pc2)
  message(SEND_ERROR "a refused input left ${WORK}/out.pc2 behind")
endif()
