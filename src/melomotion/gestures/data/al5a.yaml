# Gesture library for the thesis's Lynxmotion AL5A arm, written for melomotion. Degrees from home
# (arm raised); shoulder and elbow move only negatively (forward and down), base and head both
# ways (thesis Table 5.3). Iconic: hline, box; the six deictic pointings; three beat gestures.
robot: al5a
gestures:
  hline:
    category: iconic
    description: the head sweeps a horizontal line
    preparation: {shoulder: -40, elbow: -30, base: -20}
    strokes:
      - {base: 35}
      - {base: -20}
    recovery: home
  box:
    category: iconic
    description: the head traces a box in front of the arm
    preparation: {base: -20, shoulder: -30, elbow: -20}
    strokes:
      - {shoulder: -50}
      - {base: 30}
      - {shoulder: -30}
      - {base: -20}
    recovery: home
  point_up:
    category: deictic
    preparation: {shoulder: -10, elbow: -5}
    strokes: [{hold: 0.5}]
    recovery: home
  point_down:
    category: deictic
    preparation: {shoulder: -60, elbow: -60}
    strokes: [{hold: 0.5}]
    recovery: home
  point_left:
    category: deictic
    preparation: {base: 40, shoulder: -35, elbow: -20}
    strokes: [{hold: 0.5}]
    recovery: home
  point_right:
    category: deictic
    preparation: {base: -25, shoulder: -35, elbow: -20}
    strokes: [{hold: 0.5}]
    recovery: home
  point_forward:
    category: deictic
    preparation: {shoulder: -45, elbow: -15}
    strokes: [{hold: 0.5}]
    recovery: home
  point_back:
    category: deictic
    preparation: {shoulder: 4, elbow: -45, head: 20}
    strokes: [{hold: 0.5}]
    recovery: home
  beat_updown:
    category: beat
    preparation: {shoulder: -30, elbow: -20}
    strokes:
      - {elbow: -40}
      - {elbow: -20}
    recovery: home
  beat_leftright:
    category: beat
    preparation: {shoulder: -25, head: 25}
    strokes:
      - {head: -20}
      - {head: 25}
    recovery: home
  beat_forwardback:
    category: beat
    preparation: {shoulder: -20, elbow: -10}
    strokes:
      - {shoulder: -40}
      - {shoulder: -20}
    recovery: home
