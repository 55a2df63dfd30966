# A 4-DOF arm of ROBOTIS Dynamixel X-series servos (XM430-W350, Protocol 2.0), in the layout of the
# OpenManipulator-X: waist, shoulder, elbow, wrist. IDs 11-14 as ROBOTIS ships that arm.
# Goal position 0..4095 over one turn: 2048 at 0 degrees, 4096/360 units per degree.
# Speed limit: XM430-W350 no-load 46 rpm at 12 V (276 deg/s), planned at 65 %.
name: dxl_arm
description: 4-DOF Dynamixel XM430 arm (OpenManipulator-X layout)
references:
  - "ROBOTIS e-Manual: XM430-W350 control table, Protocol 2.0"
joints:
  - {name: waist, group: base, min: -90, max: 90, directions: both, max_speed_dps: 180, max_accel_dps2: 1200,
     controllers: {dynamixel: {channel: 11, units: dxl, zero: 2048, per_degree: "4096/360"}}}
  - {name: shoulder, group: arm, min: -100, max: 90, directions: negative, max_speed_dps: 180, max_accel_dps2: 1200,
     controllers: {dynamixel: {channel: 12, units: dxl, zero: 2048, per_degree: "4096/360"}}}
  - {name: elbow, group: arm, min: -90, max: 80, directions: negative, max_speed_dps: 180, max_accel_dps2: 1200,
     controllers: {dynamixel: {channel: 13, units: dxl, zero: 2048, per_degree: "4096/360"}}}
  - {name: wrist, group: head, min: -100, max: 110, directions: both, max_speed_dps: 180, max_accel_dps2: 1200,
     controllers: {dynamixel: {channel: 14, units: dxl, zero: 2048, per_degree: "4096/360"}}}
