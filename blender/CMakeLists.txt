# The Blender add-on as one installable zip: build/cager_blender_addon.zip
# holds cager_addon/__init__.py (Edit > Preferences > Add-ons > Install, or
# bpy.ops.preferences.addon_install). The add-on runs the cager tool, which it
# looks for in its preferences, next to itself, then in PATH.
set(CAGER_ADDON_ZIP ${PROJECT_BINARY_DIR}/cager_blender_addon.zip)
set(CAGER_ADDON_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cager_addon/__init__.py)
add_custom_command(
  OUTPUT ${CAGER_ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E rm -f ${CAGER_ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E tar cf ${CAGER_ADDON_ZIP} --format=zip cager_addon/__init__.py
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  DEPENDS ${CAGER_ADDON_SOURCES}
  COMMENT "Zipping the Blender add-on"
  VERBATIM)
add_custom_target(cager_blender_addon ALL DEPENDS ${CAGER_ADDON_ZIP})
set(CAGER_ADDON_ZIP ${CAGER_ADDON_ZIP} PARENT_SCOPE)
