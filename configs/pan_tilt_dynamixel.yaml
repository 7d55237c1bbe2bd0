# The pan-tilt mount on two Dynamixel X-series servos (XM430/XL430/XC430, in
# position control mode, Operating Mode 3) on one Protocol 2.0 bus, e.g. a
# ROBOTIS U2D2 (vsgrasp_dynamixel, DynamixelPanTilt). All fields required;
# the values written here are the defaults. Angles: pan 0 looks along the arm's
# x axis, tilt 0 is level, positive tilt looks down (as configs/robot.yaml).
port: /dev/ttyUSB0                # text, the serial device of the bus adapter
baud_bps: 1000000                 # bit/s, range [9600, 4500000], one of 9600, 57600, 115200, 1000000, 2000000, 3000000
                                  #   4000000, 4500000; must match both servos' Baud Rate (address 8)
timeout_s: 0.02                   # s, range [0.001, 1], wait for one status packet (a 2-servo Sync Read
                                  #   takes ~0.5 ms at 1 Mbit/s plus the servos' Return Delay Time)
retries: 1                        # attempts, range [0, 5], repeats of a transaction whose reply was lost or
                                  #   garbled (timeout, CRC) before the driver reports a fault
profile_velocity_rad_s: 2.0       # rad/s, range [0.03, 20], speed of both servos' motion profile, sent as
                                  #   Profile Velocity (address 112) in units of 0.229 rpm (2.0 -> 83);
                                  #   robot.yaml's pan_tilt.max_speed_rad_s is what the planner assumes
pan:
  id: 1                           # range [0, 252], servo ID, distinct from tilt.id
  zero_tick: 2048                 # ticks, range [0, 4095], Present Position at pan 0 rad (4096 ticks per turn)
  direction: 1                    # range [-1, 1], 1 or -1: 1 when pan (rad) grows with the servo's ticks
  min_rad: -1.57                  # rad, range [-3.14159, 3.14159] (pi), commands below are clipped; must map into ticks 0..4095
  max_rad: 1.57                   # rad, range [-3.14159, 3.14159] (pi), > min_rad; commands above are clipped
tilt:
  id: 2                           # range [0, 252], servo ID, distinct from pan.id
  zero_tick: 2048                 # ticks, range [0, 4095], Present Position at tilt 0 rad (level)
  direction: 1                    # range [-1, 1], 1 or -1: 1 when tilt (rad, positive looks down) grows with the ticks
  min_rad: -0.50                  # rad, range [-3.14159, 3.14159] (pi), commands below are clipped
  max_rad: 1.30                   # rad, range [-3.14159, 3.14159] (pi), > min_rad; commands above are clipped
