# Sensor noise vs filtering: the §5.3 table press (tool-space hybrid) with
# Gaussian noise on the wrist sensor, from none to twice JR3-like (fx, fy, fz std
# s/2, s/2, s N; torques s/40 N·m), through the first-order low-pass filter at
# several cut-offs (0 = no filter). Shortened: impact t_sw ≈ 1.06 s, hold to 5 s,
# slide 0.25 m in 4 s (5-9 s); the force ramp of the full scenario (12 s) is not
# reached. Each point has its own noise seed (from the sweep seed).
description: "table press: force error and alignment vs sensor noise std x filter cut-off"
scenario: table_tool_hybrid
overrides:
  - duration=9.0
  - trajectory[2].duration=2.5          # hold until 5 s, slide 5-9 s
  - outputs.metrics.settle_time=2.0     # force/alignment metrics from t_sw + 2 s (≈ 3.1 s)
  - outputs.metrics.windows=[[3.1, 5.0], [5.0, 9.0]]    # window_0: hold, window_1: slide
seed: 0
grid:
  # (fx, fy, fz, tx, ty, tz) std; the fz std is the summary column sensor.noise_std[2]
  sensor.noise_std:
    - "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"
    - "[0.05, 0.05, 0.1, 0.0025, 0.0025, 0.0025]"
    - "[0.1, 0.1, 0.2, 0.005, 0.005, 0.005]"
    - "[0.2, 0.2, 0.4, 0.01, 0.01, 0.01]"
  sensor.cutoff_hz: [0.0, 300.0, 100.0, 30.0]
metrics:
  - force_error_rms_N
  - force_error_max_N
  - sensed_force_error_rms_N
  - misalignment_rms_deg
  - misalignment_max_deg
  - contact_losses
  - position_error_rms_m
  - t_switch_s
  - window_0.force_error_rms_N
  - window_1.force_error_rms_N
figures:
  - {x: "sensor.noise_std[2]", y: force_error_rms_N, group_by: sensor.cutoff_hz}
  - {x: "sensor.noise_std[2]", y: force_error_max_N, group_by: sensor.cutoff_hz}
  - {x: "sensor.noise_std[2]", y: misalignment_max_deg, group_by: sensor.cutoff_hz}
  - {x: "sensor.noise_std[2]", y: position_error_rms_m, group_by: sensor.cutoff_hz}
# the figures' axis and legend labels, with units
labels:
  "sensor.noise_std[2]": "sensor noise std of f_z (N)"
  sensor.cutoff_hz: "sensor low-pass cutoff (Hz; 0 = none)"
  force_error_rms_N: "RMS force error, settled (N)"
  force_error_max_N: "max force error, settled (N)"
  misalignment_max_deg: "max misalignment, settled (°)"
  position_error_rms_m: "RMS position error (m)"
# legend names of the varied values
value_labels:
  sensor.cutoff_hz: {0.0: "no low-pass", 300.0: "low-pass 300 Hz", 100.0: "low-pass 100 Hz", 30.0: "low-pass 30 Hz"}
