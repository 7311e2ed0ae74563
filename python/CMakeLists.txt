# The Python package andp: the extension _andp (pybind11) plus python/andp/__init__.py. In the build tree
# the package is assembled in ${PROJECT_BINARY_DIR}/python (PYTHONPATH=build/python); cmake --install puts
# it under ANDP_PYTHON_INSTALL_DIR.
pybind11_add_module(andp_python MODULE src/module.cpp src/arrays.cpp)
target_link_libraries(andp_python PRIVATE andp andp_images andp_lasa)
set(ANDP_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python/andp)
set_target_properties(andp_python PROPERTIES OUTPUT_NAME _andp LIBRARY_OUTPUT_DIRECTORY ${ANDP_PYTHON_BUILD_DIR})
add_custom_command(TARGET andp_python POST_BUILD COMMAND ${CMAKE_COMMAND} -E copy_if_different
                   ${CMAKE_CURRENT_SOURCE_DIR}/andp/__init__.py ${ANDP_PYTHON_BUILD_DIR}/__init__.py)

# Debian's python3 reads /usr/local/lib/python3/dist-packages; other prefixes add the folder to PYTHONPATH.
set(ANDP_PYTHON_INSTALL_DIR lib/python3/dist-packages
    CACHE STRING "Where cmake --install puts the Python package andp (relative to the prefix)")
install(TARGETS andp_python LIBRARY DESTINATION ${ANDP_PYTHON_INSTALL_DIR}/andp)
install(FILES andp/__init__.py DESTINATION ${ANDP_PYTHON_INSTALL_DIR}/andp)
