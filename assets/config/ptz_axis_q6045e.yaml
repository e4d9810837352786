# preflight PTZ camera calibration (SPEC §3, thesis §2.1.1.1).
# Intrinsics per predefined zoom step, OpenCV pinhole + distortion (k1, k2, p1, p2, k3);
# a requested zoom snaps to the nearest step. Frames: R robot (X forward, Y left, Z up);
# mount_xyz_m = pan/tilt rotation centre (= optical centre) in R. PAN = TILT = 0 looks
# along +X_R; positive pan turns right, positive tilt looks up. Every key is required.
version: 1
model: "AXIS Q6045-E Mk II"
image_width: 1920
image_height: 1080
mount_xyz_m: [0.58, -0.32, 1.4]
tilt_min_deg: -20
tilt_max_deg: 90
pan_step_deg: 0.1      # pointing quantization
tilt_step_deg: 0.1
pan_repeatability_deg: 0.05   # 1-sigma
tilt_repeatability_deg: 0.05
calibration:
  - zoom: 1
    fx: 1813.124
    fy: 1813.849
    cx: 959.5
    cy: 539.5
    skew: 0
    k1: -0.25
    k2: 0.08
    p1: 2e-04
    p2: -0.00015
    k3: 0
  - zoom: 2
    fx: 3581.519
    fy: 3582.952
    cx: 959.717
    cy: 539.339
    skew: 0
    k1: -0.224377
    k2: 0.071801
    p1: 0.0001895
    p2: -0.0001421
    k3: 0
  - zoom: 3
    fx: 5333.415
    fy: 5335.548
    cx: 959.927
    cy: 539.184
    skew: 0
    k1: -0.200139
    k2: 0.064044
    p1: 0.0001789
    p2: -0.0001342
    k3: 0
  - zoom: 4
    fx: 7074.682
    fy: 7077.512
    cx: 960.128
    cy: 539.033
    skew: 0
    k1: -0.177285
    k2: 0.056731
    p1: 0.0001684
    p2: -0.0001263
    k3: 0
  - zoom: 5
    fx: 8808.088
    fy: 8811.611
    cx: 960.322
    cy: 538.887
    skew: 0
    k1: -0.155817
    k2: 0.049861
    p1: 0.0001579
    p2: -0.0001184
    k3: 0
  - zoom: 6
    fx: 10535.255
    fy: 10539.469
    cx: 960.508
    cy: 538.747
    skew: 0
    k1: -0.135734
    k2: 0.043435
    p1: 0.0001474
    p2: -0.0001105
    k3: 0
  - zoom: 7
    fx: 12257.251
    fy: 12262.154
    cx: 960.687
    cy: 538.611
    skew: 0
    k1: -0.117036
    k2: 0.037452
    p1: 0.0001368
    p2: -0.0001026
    k3: 0
  - zoom: 8
    fx: 13974.832
    fy: 13980.422
    cx: 960.857
    cy: 538.48
    skew: 0
    k1: -0.099723
    k2: 0.031911
    p1: 0.0001263
    p2: -9.47e-05
    k3: 0
  - zoom: 9
    fx: 15688.563
    fy: 15694.838
    cx: 961.02
    cy: 538.354
    skew: 0
    k1: -0.083795
    k2: 0.026814
    p1: 0.0001158
    p2: -8.68e-05
    k3: 0
  - zoom: 10
    fx: 17398.881
    fy: 17405.841
    cx: 961.175
    cy: 538.234
    skew: 0
    k1: -0.069252
    k2: 0.022161
    p1: 0.0001053
    p2: -7.89e-05
    k3: 0
  - zoom: 11
    fx: 19106.133
    fy: 19113.775
    cx: 961.323
    cy: 538.118
    skew: 0
    k1: -0.056094
    k2: 0.01795
    p1: 9.47e-05
    p2: -7.11e-05
    k3: 0
  - zoom: 12
    fx: 20810.605
    fy: 20818.929
    cx: 961.462
    cy: 538.007
    skew: 0
    k1: -0.044321
    k2: 0.014183
    p1: 8.42e-05
    p2: -6.32e-05
    k3: 0
  - zoom: 13
    fx: 22512.533
    fy: 22521.538
    cx: 961.594
    cy: 537.901
    skew: 0
    k1: -0.033934
    k2: 0.010859
    p1: 7.37e-05
    p2: -5.53e-05
    k3: 0
  - zoom: 14
    fx: 24212.115
    fy: 24221.8
    cx: 961.718
    cy: 537.8
    skew: 0
    k1: -0.024931
    k2: 0.007978
    p1: 6.32e-05
    p2: -4.74e-05
    k3: 0
  - zoom: 15
    fx: 25909.524
    fy: 25919.888
    cx: 961.835
    cy: 537.704
    skew: 0
    k1: -0.017313
    k2: 0.00554
    p1: 5.26e-05
    p2: -3.95e-05
    k3: 0
  - zoom: 16
    fx: 27604.905
    fy: 27615.947
    cx: 961.943
    cy: 537.614
    skew: 0
    k1: -0.01108
    k2: 0.003546
    p1: 4.21e-05
    p2: -3.16e-05
    k3: 0
  - zoom: 17
    fx: 29298.389
    fy: 29310.108
    cx: 962.044
    cy: 537.528
    skew: 0
    k1: -0.006233
    k2: 0.001994
    p1: 3.16e-05
    p2: -2.37e-05
    k3: 0
  - zoom: 18
    fx: 30990.089
    fy: 31002.485
    cx: 962.137
    cy: 537.447
    skew: 0
    k1: -0.00277
    k2: 0.000886
    p1: 2.11e-05
    p2: -1.58e-05
    k3: 0
  - zoom: 19
    fx: 32680.107
    fy: 32693.179
    cx: 962.222
    cy: 537.371
    skew: 0
    k1: -0.000693
    k2: 0.000222
    p1: 1.05e-05
    p2: -7.9e-06
    k3: 0
  - zoom: 20
    fx: 34368.531
    fy: 34382.278
    cx: 962.3
    cy: 537.3
    skew: 0
    k1: 0
    k2: 0
    p1: 0
    p2: 0
    k3: 0
