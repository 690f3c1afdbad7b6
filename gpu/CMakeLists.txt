# terracast_frames: the frame pipeline (core's FrameLoop with the GPU box pass as its
# start-distance source), always built: with the GPU pass, or its CPU-only
# implementation when TERRACAST_WITH_GPU is OFF.
add_library(terracast_frames STATIC src/FramePipeline.cpp)
target_include_directories(terracast_frames PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_frames PUBLIC terracast_core)
terracast_configure_target(terracast_frames)
if(NOT TERRACAST_WITH_GPU)
  target_sources(terracast_frames PRIVATE src/FramePipelineCpu.cpp)
  return()
endif()
target_sources(terracast_frames PRIVATE src/FramePipelineGpu.cpp)

# terracast_gpu: OpenGL context (headless EGL or a GLFW window), the bounding-box
# distance pass and its pipeline thread. Depends on core only (never on io).
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glfw3 CONFIG REQUIRED)
find_package(Threads REQUIRED)

# Shaders are embedded at build time as string literals (relocatable binary).
set(TERRACAST_SHADER_DIR ${PROJECT_SOURCE_DIR}/shaders)
file(GLOB TERRACAST_SHADERS CONFIGURE_DEPENDS
  ${TERRACAST_SHADER_DIR}/*.vert ${TERRACAST_SHADER_DIR}/*.frag ${TERRACAST_SHADER_DIR}/*.comp)
set(TERRACAST_SHADER_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/terracast/gpu/EmbeddedShaders.h)
add_custom_command(
  OUTPUT ${TERRACAST_SHADER_HEADER}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${TERRACAST_SHADER_HEADER} "-DSHADERS=${TERRACAST_SHADERS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${TERRACAST_SHADERS} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "Embedding GLSL shaders"
  VERBATIM)

add_library(terracast_gpu STATIC
  src/GlContext.cpp
  src/GlError.cpp
  src/BoxCut.cpp
  src/DistancePass.cpp
  src/StartPointPipeline.cpp
  src/FrameTexture.cpp
  ${TERRACAST_SHADER_HEADER}
)
target_include_directories(terracast_gpu
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# GL entry points: GL_GLEXT_PROTOTYPES against libglvnd's libOpenGL (core 4.5
# exports), dispatched to whichever EGL or GLX context is current on the thread.
target_compile_definitions(terracast_gpu PRIVATE GL_GLEXT_PROTOTYPES)
target_link_libraries(terracast_gpu
  PUBLIC terracast_core
  PRIVATE OpenGL::OpenGL OpenGL::EGL glfw Threads::Threads)
terracast_configure_target(terracast_gpu)
target_link_libraries(terracast_frames PRIVATE terracast_gpu)
