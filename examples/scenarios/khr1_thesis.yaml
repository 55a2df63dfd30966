# The scenario of the thesis's second experiment (Sunardi 2010, section 6.1): eighteen gestures,
# the six of Table 6.1 each at least once, in the thesis's order.
name: khr1_thesis
robot: khr1
library: khr1
sequence:
  - home
  - box
  - point_up_right
  - home
  - starburst
  - {gesture: box, repeat: 2}
  - point_up_right
  - home
  - {gesture: head_updown, repeat: 2}
  - head_leftright
  - point_up_right
  - {gesture: head_leftright, repeat: 2}
  - starburst
  - box
  - home
