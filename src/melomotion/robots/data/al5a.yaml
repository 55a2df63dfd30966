# The thesis's custom Lynxmotion AL5A-style 4-DOF arm (Sunardi 2010, section 5.3.3, 5.4.3,
# Table 5.3 constraints, Table 5.7 channels). 0 degrees is the home pose on every joint.
# ASC16 calibration: 1400 counts ~ 60 degrees (thesis 5.3.1.2.2); home counts 1636 (base, head)
# and 2560 (shoulder, elbow); limits are the thesis's clamp of 1000..2660 counts (Table 5.4 note).
# SSC-32 and Pololu Maestro: 1500 us centre, 2000 us ~ 180 degrees (Lynxmotion convention;
# calibrate your servos).
# Speed limits: no-load HS-422 ~286 deg/s and HS-755HB ~214 deg/s at 4.8 V, planned at 65 %.
name: al5a
description: Lynxmotion AL5A-style 4-DOF arm (base pan, shoulder, elbow, head roll), thesis Table 5.7
references:
  - "Sunardi 2010, Melodic Motion System, sections 5.3.3 and 5.4.3"
  - "Hitec HS-422 and HS-755HB data sheets (speed at 4.8 V)"
geometry:
  links_mm: {base_height: 70, upper_arm: 95, forearm: 107}
joints:
  - name: base
    group: base
    description: base pan left-right
    home: 0
    min: "1000 asc16"
    max: "2660 asc16"
    directions: both
    max_speed_dps: 186
    max_accel_dps2: 1500
    controllers:
      asc16: {channel: 1, units: asc16, zero: 1636, per_degree: "1400/60"}
      ssc32: {channel: 0, units: us, zero: 1500, per_degree: "2000/180"}
      maestro: {channel: 0, units: us, zero: 1500, per_degree: "2000/180"}
  - name: shoulder
    group: arm
    description: shoulder forward-up-back (HS-755HB)
    home: 0
    min: "1000 asc16"
    max: "2660 asc16"
    directions: negative
    max_speed_dps: 139
    max_accel_dps2: 1000
    controllers:
      asc16: {channel: 2, units: asc16, zero: 2560, per_degree: "1400/60"}
      ssc32: {channel: 1, units: us, zero: 1500, per_degree: "2000/180"}
      maestro: {channel: 1, units: us, zero: 1500, per_degree: "2000/180"}
  - name: elbow
    group: arm
    description: elbow bend
    home: 0
    min: "1000 asc16"
    max: "2660 asc16"
    directions: negative
    max_speed_dps: 186
    max_accel_dps2: 1500
    controllers:
      asc16: {channel: 3, units: asc16, zero: 2560, per_degree: "1400/60"}
      ssc32: {channel: 2, units: us, zero: 1500, per_degree: "2000/180"}
      maestro: {channel: 2, units: us, zero: 1500, per_degree: "2000/180"}
  - name: head
    group: head
    description: head/face roll left-right
    home: 0
    min: "1000 asc16"
    max: "2660 asc16"
    directions: both
    max_speed_dps: 186
    max_accel_dps2: 1500
    controllers:
      asc16: {channel: 4, units: asc16, zero: 1636, per_degree: "1400/60"}
      ssc32: {channel: 3, units: us, zero: 1500, per_degree: "2000/180"}
      maestro: {channel: 3, units: us, zero: 1500, per_degree: "2000/180"}
