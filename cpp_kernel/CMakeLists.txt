cmake_minimum_required(VERSION 3.18)
project(fastlerp_kernel LANGUAGES CXX)
if(POLICY CMP0116)
  cmake_policy(SET CMP0116 NEW)  # Ninja: paths in custom-command depfiles are made relative
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# The shared sampling headers: C++ here, GLSL in the Vulkan backend.
add_library(fastlerp_headers INTERFACE)
target_include_directories(fastlerp_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Vulkan backend: the loader is opened at run time (dlopen), so only the
# headers are needed here; the shaders are compiled to SPIR-V by glslc and
# embedded in the module.
find_path(VULKAN_HEADERS_DIR vulkan/vulkan.h)
if(NOT VULKAN_HEADERS_DIR)
  message(FATAL_ERROR "vulkan/vulkan.h not found: install the Vulkan headers "
                      "(Debian: apt-get install libvulkan-dev) or set -DVULKAN_HEADERS_DIR=")
endif()
# FL_PREBUILT_SHADERS: a folder of <name>.spv.inc that glslc made elsewhere from
# these very sources (bench/gpu.sh prepare), for a machine without glslc.
set(FL_PREBUILT_SHADERS "" CACHE PATH "folder of prebuilt <shader>.spv.inc files")
if(NOT FL_PREBUILT_SHADERS)
  find_program(GLSLC_EXECUTABLE glslc)
  if(NOT GLSLC_EXECUTABLE)
    message(FATAL_ERROR "glslc not found: the Vulkan compute shaders are compiled at build time. "
                        "Install it (Debian: apt-get install glslc) or set -DGLSLC_EXECUTABLE=")
  endif()
endif()

set(FL_SHADER_OUT ${CMAKE_CURRENT_BINARY_DIR}/shaders)
file(MAKE_DIRECTORY ${FL_SHADER_OUT})

# SPIR-V of shader `name`.comp as a C array initialiser, ${FL_SHADER_OUT}/`name`.spv.inc;
# the depfile makes an edit of any included header rebuild it.
function(fl_embed_shader name)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/src/vulkan/${name}.comp)
  set(out ${FL_SHADER_OUT}/${name}.spv.inc)
  if(FL_PREBUILT_SHADERS)
    configure_file(${FL_PREBUILT_SHADERS}/${name}.spv.inc ${out} COPYONLY)
    set(FL_SHADER_INCS ${FL_SHADER_INCS} ${out} PARENT_SCOPE)
    return()
  endif()
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${GLSLC_EXECUTABLE} --target-env=vulkan1.1 -O -Werror -mfmt=c
            -I ${CMAKE_CURRENT_SOURCE_DIR}/include -MD -MF ${out}.d -o ${out} ${src}
    DEPENDS ${src}
    DEPFILE ${out}.d
    COMMENT "glslc ${name}.comp"
    VERBATIM)
  set(FL_SHADER_INCS ${FL_SHADER_INCS} ${out} PARENT_SCOPE)
endfunction()

fl_embed_shader(parity)
fl_embed_shader(light_parity)
fl_embed_shader(render)

nanobind_add_module(_core NB_STATIC src/sampling_module.cpp src/render_module.cpp src/render.cpp
  src/bvh_build.cpp src/light_tree.cpp src/light_module.cpp src/measured_module.cpp src/vulkan/vk_runtime.cpp src/vulkan/vk_render.cpp src/vulkan/vk_bindings.cpp
  ${FL_SHADER_INCS})
find_package(Threads REQUIRED)
target_link_libraries(_core PRIVATE Threads::Threads)
target_link_libraries(_core PRIVATE fastlerp_headers ${CMAKE_DL_LIBS})
target_include_directories(_core PRIVATE ${VULKAN_HEADERS_DIR} ${FL_SHADER_OUT})
target_compile_definitions(_core PRIVATE VK_NO_PROTOTYPES)
target_compile_options(_core PRIVATE -Wall -Wextra -O3)

install(TARGETS _core LIBRARY DESTINATION fastlerp_kernel)
