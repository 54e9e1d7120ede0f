# The SyntheticAnt's body and world: the synthant.arena module (pymunk) and the sensor and
# motor groups it is wired to. Module outputs reach their groups as excitatory input one tick
# later (IQR); the motor group's act of this tick drives the wheels.
plugins: [synthant]
processes:
  arena:                       # the process name is the trace folder: /modules/arena/...
    module:
      type: synthant.arena
      params:
        arena: {kind: A}       # landmarks L1..L10 alongside the nest->feeder route (docs/model.md §10.2)
      inputs: {motor: motor}
      outputs:
        proximity: prox
        camera_landmark: cam_landmark
        camera_colour: cam_colour
        compass: compass
        odometry_code: odometry_code
        odour: odour
        contact: contact
    groups:
      prox: {shape: [8, 1], doc: "proximity rays, 1 - d/range; 0 ahead, counter-clockwise"}
      cam_landmark: {shape: [180, 1], doc: "1 where a landmark is seen (2 deg pixels)"}
      cam_colour: {shape: [36, 24], doc: "landmark colour per 10-deg sector (x) and hue channel (y)"}
      compass: {shape: [8, 1], doc: "(1 + cos(theta - phi_j)) / 2"}
      odometry_code: {shape: [8, 1], doc: "step length * compass code (m)"}
      odour: {shape: [2, 1], doc: "odour concentration at the left and right sensor"}
      contact: {shape: [2, 1], doc: "[nest, feeder] contact"}
      motor:
        shape: [4, 1]
        doc: "[forward, backward, left, right] rates; the arena clips each to [0, 1]"
        neuron: {type: linear_threshold}
        reset: episode
