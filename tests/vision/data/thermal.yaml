%YAML:1.0
---
name: thermal
image_width: 640
image_height: 512
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 690., 0., 319.5, 0., 690., 255.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.15, 0.04, 0., 0., 0. ]
time_offset_s: 0.
ptu_pivot_body_m: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0.2, 0., 0.5 ]
camera_offset_ptu_m: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0., 0., 0.1 ]
