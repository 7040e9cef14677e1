# A real robot, as far as datasheets and published measurements say (navlearn.sim.realism).
# Where no datasheet gives a number the value is an estimate, marked "estimate" with its reasoning;
# no value here was tuned to reach a result.
actuation:
  # estimate: a cmd_vel goes ROS topic -> base driver -> motor controller over a serial link
  # (TurtleBot3: turtlebot3_node -> OpenCR; Jackal: jackal_base -> its MCU); such chains run at
  # tens of milliseconds. 50 ms: half a control period.
  latency: 0.05
  # estimate: the closed velocity loop of a small DC/servo wheel drive (Dynamixel XL430 in velocity
  # mode on the TurtleBot3, the Jackal's PID loop) settles in ~0.2-0.3 s: a first-order time
  # constant of 0.1 s.
  motor_tau: 0.1
  # Borenstein & Feng 1996 (UMBmark, IEEE T-RA 12(6)): unequal wheel diameters of uncalibrated
  # differential-drive robots differ by about 0.1-1 %; 0.5 % per wheel.
  wheel_scale_std: 0.005
  # estimate: per-period slip of rubber wheels on indoor floors, 1 % of the wheel speed.
  slip_std: 0.01
localisation:
  # ROS amcl defaults: a filter update after the robot moves update_min_d = 0.2 m or turns
  # update_min_a = pi/6: about every 0.4 s at the Jackal's 0.5 m/s, 0.9 s at the Burger's
  # 0.22 m/s. 0.5 s.
  period: 0.5
  # estimate: AMCL on a known 0.05 m map, a few centimetres and about 2 degrees.
  position_std: 0.0
  heading_std: 0.0
robots:
  turtlebot3_burger:
    # ROBOTIS TurtleBot3 Burger specifications (e-manual) and turtlebot3 firmware: wheel
    # separation 160 mm.
    track_width: 0.160
    # LDS-01 datasheet (ROBOTIS / Hitachi-LG HLS-LFCD2): 300 rpm, a scan every 0.2 s.
    scan_period: 0.2
    lidar:
      # LDS-01 datasheet: 360 deg, 1 deg angular resolution, range 120-3500 mm.
      beams: 360
      fov: 6.283185307179586
      range_min: 0.12
      range_max: 3.5
      # LDS-01 datasheet precision: +-10 mm at 120-499 mm, +-3.5 % at 500-3500 mm (taken as one
      # standard deviation; the datasheet does not say).
      noise_std: 0.01
      noise_per_m: 0.035
      # estimate: missing echoes (dark or specular surfaces, grazing angles) on a few per cent of
      # beams, invalid readings on fewer.
      dropout: 0.02
      invalid: 0.005
  jackal:
    # Clearpath jackal_description urdf/jackal.urdf.xacro: track 0.37559 m between the wheels
    # (jackal_control's control.yaml scales it by wheel_separation_multiplier 1.5 for its
    # skid-steer odometry; the wheel-scale error here turns about the physical track).
    track_width: 0.37559
    # SICK LMS111 datasheet (the Jackal's standard 2D lidar, jackal_description lms1xx): 50 Hz
    # scans, faster than the 10 Hz control loop.
    scan_period: 0.0
    lidar:
      # SICK LMS111: 270 deg aperture at 0.5 deg resolution (541 beams), range to 20 m,
      # statistical error 12 mm (1 sigma); its systematic error (+-30 mm) is not modelled. Its
      # datasheet's operating range starts at 0.5 m (the range of the stated accuracy); Clearpath's
      # LMS1xx driver publishes range_min 0.01 and passes nearer returns on unchanged, so 0.01
      # (0.5 here read every obstacle within 0.25 m of the Jackal's footprint as 0.25 m away).
      beams: 541
      fov: 4.71238898038469
      angle_min: -2.356194490192345
      range_min: 0.01
      range_max: 20.0
      noise_std: 0.012
      noise_per_m: 0.0
      # estimate, as for the LDS-01.
      dropout: 0.02
      invalid: 0.005
