# Kondo KHR-1 humanoid as used in the thesis (Sunardi 2010, sections 5.4.2, Table 5.6): the 17
# original DOF (2 per shoulder, 1 per elbow, head pan, hip roll+pitch, knee, ankle pitch+roll per
# leg) plus the thesis's head tilt and two elbow rolls: 20 joints.
# Angles: 0 degrees is the home pose (standing, arms hanging at the sides). The same angle means
# the same motion on both sides (shoulder pitch +170 lifts either arm forward and up); mirrored
# servos get a negative per_degree.
# ASC16: channels 1-10 for the upper body exactly as thesis Table 5.6; 1400 counts ~ 60 degrees;
# each servo's zero chosen so its whole range stays inside the ASC16's 0..4000 counts
# (assumed mounting: calibrate your robot).
# RCB-1: board ID 0 upper body, ID 1 legs (thesis 5.4.2); positions 0..180 degrees.
# The channel order on each board is the KHR-1 default wiring as far as known (unconfirmed:
# check against your robot's RCB-1 setup before a show).
# Speeds: Kondo KRS-786ICS about 0.14 s/60 deg at 6 V (~430 deg/s, unconfirmed), planned at 65 %.
# Dance mode moves only the upper body (dance: true), and shoulders only outward/forward, so the
# arms never swing into the torso or the hips (thesis 5.3.3).
name: khr1
description: Kondo KHR-1 humanoid, 20 joints (17 original + head tilt + 2 elbow rolls)
references:
  - "Sunardi 2010, Melodic Motion System, sections 5.4.2 and Table 5.6"
  - "Kondo KHR-1 and RCB-1 manuals (Kondo Kagaku, 2004)"
geometry:
  # for the arm self-collision test (gestures/collision.py): mm, x left, y forward, z up, origin
  # between the hip joints; links are capsules of link_radius_mm. Measured off KHR-1 drawings,
  # rounded.
  link_radius_mm: 12
  body_boxes_mm:
    torso: {x: [-45, 45], y: [-35, 35], z: [0, 100]}
    hips: {x: [-40, 40], y: [-30, 30], z: [-30, 0]}
  arms:
    left: {side: 1, shoulder_mm: [60, 0, 90], upper_arm_mm: 60, forearm_mm: 65, pitch: l_shoulder_pitch, roll: l_shoulder_roll, elbow_roll: l_elbow_roll, elbow: l_elbow}
    right: {side: -1, shoulder_mm: [-60, 0, 90], upper_arm_mm: 60, forearm_mm: 65, pitch: r_shoulder_pitch, roll: r_shoulder_roll, elbow_roll: r_elbow_roll, elbow: r_elbow}
joints:
  - name: head_tilt
    group: head
    description: head tilt up-down (thesis addition)
    home: 0
    min: -30
    max: 30
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 1, units: asc16, zero: 2000, per_degree: "1400/60"}
      rcb1: {channel: 10, board: 0, units: rcb1_deg, zero: 90, per_degree: 1}
  - name: head_pan
    group: head
    description: head pan left-right
    home: 0
    min: -80
    max: 80
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 2, units: asc16, zero: 2000, per_degree: "1400/60"}
      rcb1: {channel: 1, board: 0, units: rcb1_deg, zero: 90, per_degree: 1}
  - name: l_shoulder_pitch
    group: left_arm
    description: left shoulder swing forward-up
    home: 0
    min: 0
    max: 170
    directions: positive
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 3, units: asc16, zero: 17, per_degree: "1400/60"}
      rcb1: {channel: 2, board: 0, units: rcb1_deg, zero: 0, per_degree: 1}
  - name: l_shoulder_roll
    group: left_arm
    description: left shoulder swing outward left-up
    home: 0
    min: -5
    max: 100
    directions: positive
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 4, units: asc16, zero: 900, per_degree: "1400/60"}
      rcb1: {channel: 3, board: 0, units: rcb1_deg, zero: 40, per_degree: 1}
  - name: l_elbow_roll
    group: left_arm
    description: left elbow roll in-out (thesis addition)
    home: 0
    min: -80
    max: 80
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 5, units: asc16, zero: 2000, per_degree: "1400/60"}
      rcb1: {channel: 11, board: 0, units: rcb1_deg, zero: 90, per_degree: 1}
  - name: l_elbow
    group: left_arm
    description: left elbow bend
    home: 0
    min: -10
    max: 120
    directions: positive
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 6, units: asc16, zero: 900, per_degree: "1400/60"}
      rcb1: {channel: 4, board: 0, units: rcb1_deg, zero: 40, per_degree: 1}
  - name: r_shoulder_pitch
    group: right_arm
    description: right shoulder swing forward-up
    home: 0
    min: 0
    max: 170
    directions: positive
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 7, units: asc16, zero: 3983, per_degree: "-1400/60"}
      rcb1: {channel: 5, board: 0, units: rcb1_deg, zero: 180, per_degree: -1}
  - name: r_shoulder_roll
    group: right_arm
    description: right shoulder swing outward right-up
    home: 0
    min: -5
    max: 100
    directions: positive
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 8, units: asc16, zero: 3100, per_degree: "-1400/60"}
      rcb1: {channel: 6, board: 0, units: rcb1_deg, zero: 140, per_degree: -1}
  - name: r_elbow_roll
    group: right_arm
    description: right elbow roll in-out (thesis addition)
    home: 0
    min: -80
    max: 80
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 9, units: asc16, zero: 2000, per_degree: "-1400/60"}
      rcb1: {channel: 12, board: 0, units: rcb1_deg, zero: 90, per_degree: -1}
  - name: r_elbow
    group: right_arm
    description: right elbow bend
    home: 0
    min: -10
    max: 120
    directions: positive
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: true
    controllers:
      asc16: {channel: 10, units: asc16, zero: 3100, per_degree: "-1400/60"}
      rcb1: {channel: 7, board: 0, units: rcb1_deg, zero: 140, per_degree: -1}
  - name: l_hip_roll
    group: left_leg
    description: left hip roll
    home: 0
    min: -30
    max: 30
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 1, board: 1, units: rcb1_deg, zero: 90, per_degree: 1}
  - name: l_hip_pitch
    group: left_leg
    description: left hip pitch (forward is negative)
    home: 0
    min: -90
    max: 30
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 2, board: 1, units: rcb1_deg, zero: 120, per_degree: 1}
  - name: l_knee
    group: left_leg
    description: left knee bend
    home: 0
    min: 0
    max: 130
    directions: positive
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 3, board: 1, units: rcb1_deg, zero: 25, per_degree: 1}
  - name: l_ankle_pitch
    group: left_leg
    description: left ankle pitch
    home: 0
    min: -60
    max: 60
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 4, board: 1, units: rcb1_deg, zero: 90, per_degree: 1}
  - name: l_ankle_roll
    group: left_leg
    description: left ankle roll
    home: 0
    min: -30
    max: 30
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 5, board: 1, units: rcb1_deg, zero: 90, per_degree: 1}
  - name: r_hip_roll
    group: right_leg
    description: right hip roll
    home: 0
    min: -30
    max: 30
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 6, board: 1, units: rcb1_deg, zero: 90, per_degree: -1}
  - name: r_hip_pitch
    group: right_leg
    description: right hip pitch (forward is negative)
    home: 0
    min: -90
    max: 30
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 7, board: 1, units: rcb1_deg, zero: 60, per_degree: -1}
  - name: r_knee
    group: right_leg
    description: right knee bend
    home: 0
    min: 0
    max: 130
    directions: positive
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 8, board: 1, units: rcb1_deg, zero: 155, per_degree: -1}
  - name: r_ankle_pitch
    group: right_leg
    description: right ankle pitch
    home: 0
    min: -60
    max: 60
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 9, board: 1, units: rcb1_deg, zero: 90, per_degree: -1}
  - name: r_ankle_roll
    group: right_leg
    description: right ankle roll
    home: 0
    min: -30
    max: 30
    directions: both
    max_speed_dps: 280
    max_accel_dps2: 2000
    dance: false
    controllers:
      rcb1: {channel: 10, board: 1, units: rcb1_deg, zero: 90, per_degree: -1}
