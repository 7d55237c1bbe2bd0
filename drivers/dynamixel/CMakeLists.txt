# vsgrasp_dynamixel: Dynamixel Protocol 2.0 over a serial port (Boost.Asio),
# the X-series pan-tilt driver on it (DynamixelPanTilt, a vsgrasp::PanTilt),
# and a simulated servo bus on a pseudo-terminal that the tests and
# `vsgrasp bench dynamixel` run the driver against. No public header includes Boost.
find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(Threads REQUIRED)
add_library(vsgrasp_dynamixel
  src/protocol.cpp
  src/serial_bus.cpp
  src/dynamixel_pan_tilt.cpp
  src/servo_bus_simulator.cpp
)
target_include_directories(vsgrasp_dynamixel PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_dynamixel PUBLIC vsgrasp_drivers PRIVATE Boost::system Threads::Threads)
vsgrasp_install_library(vsgrasp_dynamixel)
