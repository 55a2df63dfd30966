# Gesture library for the Kondo KHR-1, written for melomotion. Angles in degrees from home
# (standing, arms at the sides). The thesis set (section 6.1, Table 6.1): box, point_up_right,
# starburst, head_updown, head_leftright (and the built-in home); the six deictic pointings and
# the three beat gestures of section 5.2.2. Every pose stays inside the joint limits and keeps the
# arms clear of the torso and hips (tests/test_gestures.py checks both).
robot: khr1
gestures:
  box:
    category: iconic
    description: the right hand draws a box in front of the chest
    preparation: {r_shoulder_pitch: 70, r_shoulder_roll: 10, r_elbow: 20}
    strokes:
      - {r_shoulder_pitch: 110}
      - {r_shoulder_roll: 45}
      - {r_shoulder_pitch: 70}
      - {r_shoulder_roll: 10}
    recovery: home
  starburst:
    category: iconic
    description: both hands gather in front, then burst up and out
    preparation: {l_shoulder_pitch: 80, r_shoulder_pitch: 80, l_shoulder_roll: 5, r_shoulder_roll: 5, l_elbow: 70, r_elbow: 70}
    strokes:
      - {l_shoulder_pitch: 150, r_shoulder_pitch: 150, l_shoulder_roll: 60, r_shoulder_roll: 60, l_elbow: 0, r_elbow: 0}
    recovery: home
  head_updown:
    category: beat
    description: nod
    preparation: {head_tilt: 20}
    strokes:
      - {head_tilt: -20}
      - {head_tilt: 20}
    recovery: home
  head_leftright:
    category: beat
    description: shake the head
    preparation: {head_pan: 40}
    strokes:
      - {head_pan: -40}
      - {head_pan: 40}
    recovery: home
  point_up_right:
    category: deictic
    description: the right arm points up
    preparation: {r_shoulder_pitch: 170, r_shoulder_roll: 15}
    strokes: [{hold: 0.5}]
    recovery: home
  point_up:
    category: deictic
    description: both arms point straight up
    preparation: {l_shoulder_pitch: 165, r_shoulder_pitch: 165, l_shoulder_roll: 5, r_shoulder_roll: 5}
    strokes: [{hold: 0.5}]
    recovery: home
  point_down:
    category: deictic
    description: the right arm points down and forward at the floor
    preparation: {r_shoulder_pitch: 35, r_shoulder_roll: 15}
    strokes: [{hold: 0.5}]
    recovery: home
  point_left:
    category: deictic
    description: the left arm points to the robot's left
    preparation: {l_shoulder_roll: 90, head_pan: 30}
    strokes: [{hold: 0.5}]
    recovery: home
  point_right:
    category: deictic
    description: the right arm points to the robot's right
    preparation: {r_shoulder_roll: 90, head_pan: -30}
    strokes: [{hold: 0.5}]
    recovery: home
  point_forward:
    category: deictic
    description: the right arm points straight ahead
    preparation: {r_shoulder_pitch: 90, r_shoulder_roll: 5}
    strokes: [{hold: 0.5}]
    recovery: home
  point_back:
    category: deictic
    description: the right thumb points back over the shoulder
    preparation: {r_shoulder_pitch: 150, r_shoulder_roll: 30, r_elbow: 110}
    strokes: [{hold: 0.5}]
    recovery: home
  beat_updown:
    category: beat
    description: the right forearm beats up and down
    preparation: {r_shoulder_pitch: 60, r_elbow: 50}
    strokes:
      - {r_shoulder_pitch: 80, r_elbow: 70}
      - {r_shoulder_pitch: 60, r_elbow: 50}
    recovery: home
  beat_leftright:
    category: beat
    description: the right forearm beats in and out in front of the body
    preparation: {r_shoulder_pitch: 70, r_elbow: 60}
    strokes:
      - {r_elbow_roll: 30}
      - {r_elbow_roll: -30}
    recovery: home
  beat_forwardback:
    category: beat
    description: both arms swing forward and back
    preparation: {l_shoulder_pitch: 30, r_shoulder_pitch: 30, l_elbow: 40, r_elbow: 40}
    strokes:
      - {l_shoulder_pitch: 60, r_shoulder_pitch: 60}
      - {l_shoulder_pitch: 30, r_shoulder_pitch: 30}
    recovery: home
