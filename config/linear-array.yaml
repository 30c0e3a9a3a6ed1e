# A linear array of 20 cameras on a rail, ~70 mm apart, on an opaque 28x17 checkerboard: the
# multi-camera rig captured with global sets only (no intrinsic sets), which the joint solve
# calibrates (docs/method.md). rigcal-sim render --scenario linear-array lays it out.
# The serials are placeholders (GigE acA1920-40gm). Keys, units and defaults: docs/formats.md.
rig:
  name: linear-array
  master: cam10
cameras:
  - name: cam01
    device: "24000001"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam02
    device: "24000002"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam03
    device: "24000003"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam04
    device: "24000004"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam05
    device: "24000005"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam06
    device: "24000006"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam07
    device: "24000007"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam08
    device: "24000008"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam09
    device: "24000009"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam10
    device: "24000010"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam11
    device: "24000011"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam12
    device: "24000012"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam13
    device: "24000013"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam14
    device: "24000014"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam15
    device: "24000015"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam16
    device: "24000016"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam17
    device: "24000017"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam18
    device: "24000018"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam19
    device: "24000019"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
  - name: cam20
    device: "24000020"
    backend: aravis
    side: front
    image_size: [1920, 1200]
    pixel_format: Mono8
    exposure_us: 8000
board:
  inner_corners: [28, 17]
  square_mm: 30
  glass:
    thickness_mm: 0
    estimate_index: false
    estimate_thickness: false
trigger:
  mode: software
  timeout_ms: 1000
  max_spread_ms: 5
quality:
  min_global_sets: 3
  min_intrinsic_sets: 0
calibration:
  method: joint
