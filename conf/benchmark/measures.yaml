# The benchmark's measures: which group measures each, its unit, the paper's value (null where
# the paper has none) and its gate (null: reported only). The gates are the table of the issue
# "Policies at the paper's level under the honest benchmark"; each holds at the unfavourable end
# of the 95 % interval over seeds (locomanip/benchmark/stats.py). `policy` is the role whose
# checkpoint the row measures (the benchmark records its sha256).
# op: "<=", ">=", "between" (value: [lo, hi]) or "==" (every seed equal to value).
measures:
  # upper: 1000 Alg. 1 goals per seed, the fixed torso, Table III's upper draw without hand pushes
  upper_position_error_m:      {group: upper, unit: m, paper: 0.03, gate: {op: "<=", value: 0.030}, policy: upper}
  upper_orientation_error_rad: {group: upper, unit: rad, paper: 0.11, gate: {op: "<=", value: 0.11}, policy: upper}
  upper_action_rate:           {group: upper, unit: "1", paper: null, gate: {op: "<=", value: 0.30}, policy: upper}
  upper_position_error_worst_hand_m: {group: upper, unit: m, paper: null, gate: null, policy: upper}
  # lower: the command grid (v*_x 0/0.5/1 m/s x w*_z 0/+-1 rad/s), nominal model, a seed changes the start
  lower_f0_lin_vel_error_mps:  {group: lower, unit: m/s, paper: null, gate: null, policy: lower}
  lower_f0_ang_vel_error_radps: {group: lower, unit: rad/s, paper: null, gate: null, policy: lower}
  lower_f0_fall_rate:          {group: lower, unit: fraction, paper: null, gate: null, policy: lower}
  lower_f20_lin_vel_error_mps: {group: lower, unit: m/s, paper: null, gate: null, policy: lower}
  lower_f40_lin_vel_error_mps: {group: lower, unit: m/s, paper: null, gate: null, policy: lower}
  lower_f40_fall_rate:         {group: lower, unit: fraction, paper: null, gate: null, policy: lower}
  # the same grid with Table III's randomisation and pushes on
  lower_f0_lin_vel_error_mps_dr:  {group: lower_dr, unit: m/s, paper: null, gate: {op: "<=", value: 0.15}, policy: lower}
  lower_f0_ang_vel_error_radps_dr: {group: lower_dr, unit: rad/s, paper: null, gate: {op: "<=", value: 0.30}, policy: lower}
  lower_f0_fall_rate_dr:          {group: lower_dr, unit: fraction, paper: null, gate: {op: "<=", value: 0.02}, policy: lower}
  lower_f20_lin_vel_error_mps_dr: {group: lower_dr, unit: m/s, paper: null, gate: null, policy: lower}
  lower_f40_lin_vel_error_mps_dr: {group: lower_dr, unit: m/s, paper: null, gate: {op: "<=", value: 0.25}, policy: lower}
  lower_f40_fall_rate_dr:         {group: lower_dr, unit: fraction, paper: null, gate: {op: "<=", value: 0.05}, policy: lower}
  # walk: v* = 0.7 m/s straight, both hands' targets 0.9 m with zero roll and pitch, per hand
  walk_oscillation_left_m:     {group: walk, unit: m, paper: null, gate: null, policy: delta}
  walk_oscillation_right_m:    {group: walk, unit: m, paper: null, gate: null, policy: delta}
  walk_oscillation_worst_m:    {group: walk, unit: m, paper: 0.015, gate: {op: "<=", value: 0.015}, policy: delta}
  walk_oscillation_worst_zero_m: {group: walk, unit: m, paper: null, gate: null, policy: delta}
  walk_oscillation_worst_torso_frame_m: {group: walk, unit: m, paper: 0.035, gate: null, policy: delta}
  walk_peak_to_peak_worst_m:   {group: walk, unit: m, paper: null, gate: null, policy: delta}
  walk_reduction_worst_vs_zero: {group: walk, unit: fraction, paper: null, gate: null, policy: delta}
  walk_reduction_worst_vs_torso_frame: {group: walk, unit: fraction, paper: 0.57, gate: {op: ">=", value: 0.50}, policy: delta}
  walk_yaw_drift_radps:        {group: walk, unit: rad/s, paper: null, gate: {op: "<=", value: 0.05}, policy: delta}
  walk_speed_mps:              {group: walk, unit: m/s, paper: null, gate: {op: "between", value: [0.6, 0.8]}, policy: delta}
  walk_fall_rate:              {group: walk, unit: fraction, paper: null, gate: null, policy: delta}
  # payload: 4 kg on the left palm at 4 s, standing
  payload_hand_drop_worst_m:   {group: payload, unit: m, paper: null, gate: {op: "<=", value: 0.025}, policy: delta}
  payload_hand_drop_zero_m:    {group: payload, unit: m, paper: null, gate: null, policy: delta}
  # the cart (112.8 kg), the grip that gives no vertical support (grip=slide)
  cart_push_displacement_10s_m: {group: cart_push, unit: m, paper: null, gate: {op: ">=", value: 3.0}, policy: delta}
  cart_push_fall_rate:         {group: cart_push, unit: fraction, paper: null, gate: {op: "==", value: 0.0}, policy: delta}
  cart_pull_displacement_10s_m: {group: cart_pull, unit: m, paper: null, gate: {op: "<=", value: -1.5}, policy: delta}
  cart_pull_fall_rate:         {group: cart_pull, unit: fraction, paper: null, gate: {op: "==", value: 0.0}, policy: delta}
  cart_vertical_support_n:     {group: cart_push, unit: N, paper: null, gate: null, policy: delta}
  cart_vertical_support_p95_n: {group: cart_push, unit: N, paper: null, gate: null, policy: delta}
  cart_lateral_force_n:        {group: cart_push, unit: N, paper: null, gate: null, policy: delta}
  cart_grip_torque_nm:         {group: cart_push, unit: N m, paper: null, gate: null, policy: delta}
  cart_hand_force_n:           {group: cart_push, unit: N, paper: null, gate: null, policy: delta}
  cart_pull_hand_force_n:      {group: cart_pull, unit: N, paper: null, gate: null, policy: delta}
  # the same drive with the palms welded to the cart (it can carry the robot), beside
  cart_push_weld_displacement_10s_m: {group: cart_push_weld, unit: m, paper: null, gate: null, policy: delta}
  cart_push_weld_vertical_support_n: {group: cart_push_weld, unit: N, paper: null, gate: null, policy: delta}
  # letters: every shipped letter (conf/letters.yaml) on both hands, the worst RMS
  letters_rms_worst_m:         {group: letters, unit: m, paper: null, gate: {op: "<=", value: 0.020}, policy: upper_precise}
  letters_time_aligned_worst_m: {group: letters, unit: m, paper: null, gate: null, policy: upper_precise}
  # squat: h* lowers 10 cm, the hands hold 0.9 m
  squat_torso_drop_m:          {group: squat, unit: m, paper: 0.10, gate: {op: ">=", value: 0.09}, policy: delta}
  # the worse hand's mean |z - 0.9 m| (the gate's), and |mean of the two hands' z - 0.9 m| (reported:
  # one hand high and one low cancel in it)
  squat_hand_height_error_worst_m: {group: squat, unit: m, paper: null, gate: {op: "<=", value: 0.010}, policy: delta}
  squat_hand_height_error_m:   {group: squat, unit: m, paper: null, gate: null, policy: delta}
  squat_prior_only_torso_drop_m: {group: squat, unit: m, paper: null, gate: null, policy: lower}
  squat_trained_lower_torso_drop_m: {group: squat, unit: m, paper: null, gate: null, policy: lower_squat}
  # sim2sim: the ONNX chain at 2 ms x 10, the walk
  sim2sim_walk_fall_rate:      {group: sim2sim_walk, unit: fraction, paper: null, gate: {op: "==", value: 0.0}, policy: delta}
  sim2sim_walk_oscillation_worst_m: {group: sim2sim_walk, unit: m, paper: null, gate: null, policy: delta}

# tiers: how many seeds and how much of each group; the test seeds are 1..N, the validation
# seeds 1001..1000+N (never used for a number that is reported; docs/benchmark.md)
tiers:
  smoke: {seeds: 2, upper_goals: 16, lower_episodes_per_cell: 1, lower_episode_s: 2.0, walk_s: 4.0, payload_s: 6.0,
          cart_s: 8.0, letters_trace_s: 1.0, squat_s: 8.0, sim2sim_s: 3.0}
  quick: {seeds: 3, upper_goals: 300, lower_episodes_per_cell: 2, lower_episode_s: 10.0, walk_s: 20.0, payload_s: 12.0,
          cart_s: 20.0, letters_trace_s: 8.0, squat_s: 10.0, sim2sim_s: 20.0}
  full:  {seeds: 10, upper_goals: 1000, lower_episodes_per_cell: 8, lower_episode_s: 20.0, walk_s: 20.0, payload_s: 12.0,
          cart_s: 20.0, letters_trace_s: 8.0, squat_s: 10.0, sim2sim_s: 20.0}
