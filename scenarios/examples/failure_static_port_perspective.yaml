# Field failure (thesis §3.7.1.3): 10 of 138 static-port images gave "object not found" because
# of severe perspective distortion (the four frame arcs no longer have equal size). The robot
# stands far forward of the static ports, looking back along the fuselage at a grazing angle.
version: 1
description: strong perspective on the static port (object not found)
seed: 43
robot:
  poses:
    - {id: grazing_fwd, x_m: {uniform: [0.5, 1.5]}, y_m: {uniform: [-4.0, -3.0]}, heading_deg: {uniform: [15, 30]}}
items:
  static_port_left_fwd: {state: {choice: [uncovered, covered_type1]}}
environment: {site: tarmac, time: day, sky: clear}
