%YAML:1.0
---
name: colour
image_width: 768
image_height: 576
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 820., 0., 383.5, 0., 820., 287.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.12, 0.03, 0., 0., 0. ]
time_offset_s: 0.04
ptu_pivot_body_m: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0.2, 0., 0.5 ]
camera_offset_ptu_m: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0., 0.12, 0.1 ]
