# rig.yaml: how the SV2 rig is wired (docs/rig.md). Used by `softshape run --devices rig.yaml`.
# Motors and IMUs are matched to the robot file by name; every robot motor and IMU must be listed.
# Every physical quantity carries its unit ("3 ms", "1.5 A", "100 Hz"; a bare number is refused);
# device registers are integers with their unit in the key (current_limit_lsb).

bus:                          # one U2D2 (FTDI) with the four XH430-W350 daisy-chained
  port: /dev/ttyUSB0          # or a stable /dev/serial/by-id/usb-FTDI_..._U2D2... path
  baud: 4000000               # the motors' Baud Rate(8) must already match (7 = 4.5M, 6 = 4M, 3 = 1M)
  return_delay_time: 0 us     # written at setup (EEPROM, torque off), steps of 2 us; factory 500 us
  current_limit_lsb: 648      # Current Limit(38) written at setup [LSB of 2.69 mA]; 648 = 1.74 A
  fast_sync_read: false       # Fast Sync Read (0x8A) instead of Sync Read
  reply_timeout: 3 ms         # allowance beyond the wire time (USB latency, turnaround)

motors:                       # robot-file motor name -> bus ID (direction: robot file)
  - {name: M1, id: 1}
  - {name: M2, id: 2}
  - {name: M3, id: 3}
  - {name: M4, id: 4}

imus:                         # BNO055 breakouts in UART mode (PS1 = 1, PS0 = 0) on USB-serial adapters
  - {name: imu_S1, port: /dev/ttyUSB1}
  - {name: imu_S2, port: /dev/ttyUSB2, mount: [1, 0, 0, 0]}  # optional R_tip_imu override (w, x, y, z)
imu_reply_timeout: 10 ms      # wait for one whole BNO055 reply

loop:
  rate: 100 Hz                # 1 .. 1000 Hz (two BNO055 at 115200 baud take ~2.5 ms per tick)
  sched_fifo_priority: 50     # 0 = leave the scheduler alone; needs CAP_SYS_NICE or RLIMIT_RTPRIO
  lock_memory: true           # mlockall; needs CAP_IPC_LOCK or a large RLIMIT_MEMLOCK

safety:                       # docs/rig.md "Safety policy"
  max_current: 1.5 A          # |goal current| limit (clamped, not a fault); 0 A = Current Limit
  max_sensor_age: 50 ms       # IMU or motor silent for longer: ramp down, then torque off
  max_consecutive_bus_errors: 2   # the third failed sync read in a row: torque off
  ramp_down_ticks: 10         # ticks from a ramp-down fault, Ctrl-C or the end of the run to zero
  bending_margin: 0.1 rad     # added to the robot file's max_bending
  elongation_margin: 5 mm     # added to its elongation limits
