# One-line mutants for the mutation check (scripts/mutate.sh, docs/testing.md). Each: an id, the
# kind of bug, why it is a realistic bug, the edits (file, the exact original text found once,
# its replacement; a bug in both twins edits both), and the tests that should catch it. Matched
# on text, not line numbers: a text no longer found is reported 'stale'. Twin tests
# (test_filter_kernel, test_kernels, test_kernel_layout, test_node_equals_replay) do not count.

# -- core/attitude: magnetometer heading (mag_heading.py and its C twin) --------------------------
- id: mag-rejection-budget-ignored
  kind: filter branch only a long disturbance reaches
  why: a disturbance longer than mag_max_rejection_time is rejected for ever (the budget never runs out)
  edits:
    - {file: frames_kin/core/attitude/mag_heading.py, old: "if self.reject_t <= self.max_rejection_time:", new: "if True:"}
    - {file: frames_kin/core/_filter.c, old: "if (g->reject_t <= g->max_rejection_time) {", new: "if (1) {"}
  tests: [test/test_mag_heading.py, test/test_filter_kernel.py]
- id: mag-rejection-factor-multiplies
  kind: filter branch only a long disturbance reaches
  why: after the budget the gain is multiplied instead of divided by the rejection factor
  edits:
    - {file: frames_kin/core/attitude/mag_heading.py, old: "k /= self.rejection_factor", new: "k *= self.rejection_factor"}
    - {file: frames_kin/core/_filter.c, old: "k /= g->rejection_factor;", new: "k *= g->rejection_factor;"}
  tests: [test/test_mag_heading.py]
- id: mag-rejection-payback-sign
  kind: filter branch only a long disturbance reaches
  why: undisturbed time adds to the spent budget instead of paying it back
  edits:
    - {file: frames_kin/core/attitude/mag_heading.py, old: "self.reject_t = max(self.reject_t - self.rejection_factor * dt, 0.0)", new: "self.reject_t = max(self.reject_t + self.rejection_factor * dt, 0.0)"}
    - {file: frames_kin/core/_filter.c, old: "g->reject_t = PMAX(g->reject_t - g->rejection_factor * dt, 0.0);", new: "g->reject_t = PMAX(g->reject_t + g->rejection_factor * dt, 0.0);"}
  tests: [test/test_mag_heading.py, test/test_aiding.py::test_a_magnetic_disturbance_is_rejected]
- id: mag-norm-threshold-unscaled
  kind: threshold read wrongly
  why: the relative norm threshold compared as an absolute one (no factor of the reference norm)
  edits:
    - {file: frames_kin/core/attitude/mag_heading.py, old: "if abs(norm - self.ref_norm) < nth * self.ref_norm and abs(dip - self.ref_dip) < dth:", new: "if abs(norm - self.ref_norm) < nth and abs(dip - self.ref_dip) < dth:"}
  tests: [test/test_mag_heading.py, test/test_aiding.py::test_a_magnetic_disturbance_is_rejected]
- id: mag-dip-threshold-doubled
  kind: threshold read wrongly
  why: the dip limit taken twice as wide (degrees halved twice on the way in)
  edits:
    - {file: frames_kin/core/attitude/mag_heading.py, old: "if abs(norm - self.ref_norm) < nth * self.ref_norm and abs(dip - self.ref_dip) < dth:", new: "if abs(norm - self.ref_norm) < nth * self.ref_norm and abs(dip - self.ref_dip) < 2.0 * dth:"}
  tests: [test/test_mag_heading.py, test/test_aiding.py::test_a_magnetic_disturbance_is_rejected]
- id: mag-declination-sign
  kind: sign
  why: the declination subtracted instead of added (both twins)
  edits:
    - {file: frames_kin/core/attitude/mag_heading.py, old: "dis = _wrap(self.declination - math.atan2(m[1], m[0]) - self.delta)", new: "dis = _wrap(-self.declination - math.atan2(m[1], m[0]) - self.delta)"}
    - {file: frames_kin/core/_filter.c, old: "double dis = wrap(g->declination - atan2(m[1], m[0]) - g->delta);", new: "double dis = wrap(-g->declination - atan2(m[1], m[0]) - g->delta);"}
  tests: [test/test_aiding.py::test_declination_turns_the_heading, test/test_mag_heading.py::test_the_declination_turns_the_heading]
# -- core/attitude: rest detector (rest.py and its C twin) ----------------------------------------
- id: rest-accel-threshold-unsquared
  kind: threshold read wrongly
  why: a squared distance compared with the unsquared accel threshold (m^2/s^4 against m/s^2)
  edits:
    - {file: frames_kin/core/attitude/rest.py, old: "if d0 * d0 + d1 * d1 + d2 * d2 >= self.accel_threshold * self.accel_threshold:", new: "if d0 * d0 + d1 * d1 + d2 * d2 >= self.accel_threshold:"}
    - {file: frames_kin/core/_filter.c, old: "if (d0 * d0 + d1 * d1 + d2 * d2 >= r->accel_threshold * r->accel_threshold) {", new: "if (d0 * d0 + d1 * d1 + d2 * d2 >= r->accel_threshold) {"}
  tests: [test/test_rest.py]
- id: rest-gyro-threshold-unsquared
  kind: threshold read wrongly
  why: a squared distance compared with the unsquared gyro threshold
  edits:
    - {file: frames_kin/core/attitude/rest.py, old: "if (d0 * d0 + d1 * d1 + d2 * d2 >= self.gyro_threshold * self.gyro_threshold", new: "if (d0 * d0 + d1 * d1 + d2 * d2 >= self.gyro_threshold"}
    - {file: frames_kin/core/_filter.c, old: "if (d0 * d0 + d1 * d1 + d2 * d2 >= r->gyro_threshold * r->gyro_threshold", new: "if (d0 * d0 + d1 * d1 + d2 * d2 >= r->gyro_threshold"}
  tests: [test/test_rest.py]
- id: rest-min-duration-halved
  kind: threshold read wrongly
  why: rest declared after half of rest_min_duration
  edits:
    - {file: frames_kin/core/attitude/rest.py, old: "if self.steady_t >= self.min_duration:", new: "if self.steady_t >= 0.5 * self.min_duration:"}
    - {file: frames_kin/core/_filter.c, old: "if (r->steady_t >= r->min_duration)", new: "if (r->steady_t >= 0.5 * r->min_duration)"}
  tests: [test/test_rest.py]
- id: rest-max-rate-ignored
  kind: threshold read wrongly
  why: a slow steady turn taken for rest (the max_rate bound ten times too wide)
  edits:
    - {file: frames_kin/core/attitude/rest.py, old: "m = self.max_rate", new: "m = 10.0 * self.max_rate"}
    - {file: frames_kin/core/_filter.c, old: "double m = r->max_rate;", new: "double m = 10.0 * r->max_rate;"}
  tests: [test/test_rest.py]
# -- core/attitude: aiding (aiding.py and its C twin) ---------------------------------------------
- id: cov-heading-growth-doubled
  kind: covariance too large
  why: the heading sigma grows twice as fast as the bias uncertainty makes it
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "self._P_head += P[2][2] * dt * dt + 2.0 * math.sqrt(P[2][2] * self._P_head) * dt", new: "self._P_head += 4.0 * P[2][2] * dt * dt + 4.0 * math.sqrt(P[2][2] * self._P_head) * dt"}
    - {file: frames_kin/core/_filter.c, old: "F->P_head += P[2][2] * dt * dt + 2.0 * sqrt(P[2][2] * F->P_head) * dt;", new: "F->P_head += 4.0 * P[2][2] * dt * dt + 4.0 * sqrt(P[2][2] * F->P_head) * dt;"}
  tests: [test/test_aiding_covariance.py, test/test_filter_kernel.py]
- id: cov-inclination-growth-doubled
  kind: covariance too large
  why: the inclination sigma grows from both horizontal bias variances summed, not their mean
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "self._P_incl += 0.5 * sh * dt * dt + 2.0 * math.sqrt(0.5 * sh * self._P_incl) * dt", new: "self._P_incl += 2.0 * sh * dt * dt + 2.0 * math.sqrt(2.0 * sh * self._P_incl) * dt"}
    - {file: frames_kin/core/_filter.c, old: "F->P_incl += 0.5 * sh * dt * dt + 2.0 * sqrt(0.5 * sh * F->P_incl) * dt;", new: "F->P_incl += 2.0 * sh * dt * dt + 2.0 * sqrt(2.0 * sh * F->P_incl) * dt;"}
  tests: [test/test_aiding_covariance.py]
- id: cov-inclination-growth-halved
  kind: covariance too small
  why: the inclination sigma grows at half the rate
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "self._P_incl += 0.5 * sh * dt * dt + 2.0 * math.sqrt(0.5 * sh * self._P_incl) * dt", new: "self._P_incl += 0.125 * sh * dt * dt + 2.0 * math.sqrt(0.125 * sh * self._P_incl) * dt"}
    - {file: frames_kin/core/_filter.c, old: "F->P_incl += 0.5 * sh * dt * dt + 2.0 * sqrt(0.5 * sh * F->P_incl) * dt;", new: "F->P_incl += 0.125 * sh * dt * dt + 2.0 * sqrt(0.125 * sh * F->P_incl) * dt;"}
  tests: [test/test_aiding_covariance.py]
- id: cov-heading-floor-doubled
  kind: covariance too large
  why: the aided heading variance drawn towards twice the mag_stddev_floor_deg sigma
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "floor = (a.mag_stddev_floor_deg * _D2R) ** 2", new: "floor = (2.0 * a.mag_stddev_floor_deg * _D2R) ** 2"}
    - {file: frames_kin/core/_filter.c, old: "F->P_head += k * (F->mag_floor - F->P_head);", new: "F->P_head += k * (4.0 * F->mag_floor - F->P_head);"}
  tests: [test/test_aiding_covariance.py, test/test_aiding.py::test_published_covariance_is_honest_on_broad]
- id: cov-inclination-floor-doubled
  kind: covariance too large
  why: the aided inclination variance drawn towards twice the accel_stddev_floor_deg sigma
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "floor = (a.accel_stddev_floor_deg * _D2R) ** 2", new: "floor = (2.0 * a.accel_stddev_floor_deg * _D2R) ** 2"}
    - {file: frames_kin/core/_filter.c, old: "F->P_incl += k * (F->acc_floor - F->P_incl);", new: "F->P_incl += k * (4.0 * F->acc_floor - F->P_incl);"}
  tests: [test/test_aiding_covariance.py, test/test_aiding.py::test_published_covariance_is_honest_on_broad]
- id: accel-excursion-time-ignored
  kind: filter branch only an acceleration held for seconds reaches
  why: a lasting excursion is never dropped (its time compared with ten times accel_rejection_time)
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "elif self._exc_t > a.accel_rejection_time:", new: "elif self._exc_t > 10.0 * a.accel_rejection_time:"}
  tests: [test/test_aiding.py::test_a_lasting_acceleration_is_rejected_with_the_gate_and_counted, test/test_aiding_excursion.py]
- id: accel-excursion-release-inverted
  kind: filter branch only an acceleration held for seconds reaches
  why: the held samples are released when the velocity is large, not when it is back
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "slow = v[0] * v[0] + v[1] * v[1] < a.accel_release_velocity ** 2", new: "slow = v[0] * v[0] + v[1] * v[1] < a.accel_release_velocity"}
  tests: [test/test_aiding.py::test_a_tap_that_returns_is_used_and_not_counted, test/test_aiding.py::test_a_lasting_acceleration_is_rejected_with_the_gate_and_counted, test/test_aiding_excursion.py]
- id: mag-max-age-ignored
  kind: threshold read wrongly
  why: a field older than mag_max_age is applied (the age in s compared with ns)
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "if t_at - s > self.aiding.mag_max_age * 1e9:", new: "if t_at - s > self.aiding.mag_max_age * 1e18:"}
  tests: [test/test_aiding.py::test_magnetometer_order_late_stale_and_missing]
- id: bias-rest-variance
  kind: filter branch
  why: the rest measurement weighted with the motion sigma (the bias follows slowly at rest)
  edits:
    - {file: frames_kin/core/attitude/gyro_bias.py, old: "s = self.sigma_rest * self.sigma_rest", new: "s = self.sigma_motion * self.sigma_motion"}
    - {file: frames_kin/core/_filter.c, old: "double s = k->sigma_rest * k->sigma_rest;", new: "double s = k->sigma_motion * k->sigma_motion;"}
  tests: [test/test_gyro_bias.py, test/test_aiding.py::test_a_bias_step_is_tracked_in_motion_and_at_rest]
- id: bias-update-sign
  kind: filter branch
  why: the Kalman update subtracts the correction
  edits:
    - {file: frames_kin/core/attitude/gyro_bias.py, old: "b[i] = min(max(b[i] + K[i][0] * e[0]", new: "b[i] = min(max(b[i] - K[i][0] * e[0]"}
  tests: [test/test_aiding.py::test_a_bias_step_is_tracked_in_motion_and_at_rest]
# -- core/attitude: integrator and Magnus (integrator.py, magnus.py, _integrator.c) ----------------
- id: exp-holds-the-new-rate
  kind: what exp holds over a step
  why: exp steps with the new sample's rate instead of holding the previous one (instantaneous)
  edits:
    - {file: frames_kin/core/attitude/integrator.py, old: "self.q = _q_times_exp(self.q, prev[1] * dt, prev[2] * dt, prev[3] * dt)", new: "self.q = _q_times_exp(self.q, wx * dt, wy * dt, wz * dt)"}
    - {file: frames_kin/core/_integrator.c, old: "fk_q_times_exp(self->q, prev[1] * dt, prev[2] * dt, prev[3] * dt);", new: "fk_q_times_exp(self->q, wx * dt, wy * dt, wz * dt);"}
  tests: [test/test_integrator.py::test_what_exp_holds_over_a_step, test/test_integrator.py::test_causal_output_uses_no_future_sample, test/test_kernels.py::test_hot_path_is_bit_identical_to_python]
- id: exp-holds-the-new-rate-python-twin
  kind: what exp holds over a step (the Python twin only, which the compiled hot path hides)
  why: the pure-Python hot path's exp steps with the new rate
  edits:
    - {file: frames_kin/core/attitude/integrator.py, old: "self.q = _q_times_exp(self.q, prev[1] * dt, prev[2] * dt, prev[3] * dt)", new: "self.q = _q_times_exp(self.q, wx * dt, wy * dt, wz * dt)"}
  tests: [test/test_integrator.py::test_what_exp_holds_over_a_step, test/test_kernels.py::test_hot_path_is_bit_identical_to_python]
- id: magnus4-commutator-halved-python-twin
  kind: integrator (the Python twin only)
  why: the 4th-order Magnus commutator term at half its weight (coning becomes second order)
  edits:
    - {file: frames_kin/core/attitude/magnus.py, old: "    k = _K2 * h", new: "    k = 0.5 * _K2 * h"}
  tests: [test/test_integrator.py::test_the_pure_python_hot_path_has_the_same_orders, test/test_kernels.py::test_hot_path_is_bit_identical_to_python]
- id: exp-slow-path-holds-the-new-rate
  kind: what exp holds over a step
  why: the slow path (earth rate, constant_dt, the non-Magnus methods) treats every sample as an average
  edits:
    - {file: frames_kin/core/attitude/integrator.py, old: "if self._average:                 # the sample is the mean over this interval", new: "if True:                 # the sample is the mean over this interval"}
  tests: [test/test_integrator.py::test_what_exp_holds_over_a_step, test/test_integrator.py::test_convergence_order]
- id: magnus-spacing-rule-ignored
  kind: sample periods that change
  why: the full polynomial is used on unevenly spaced stamps
  edits:
    - {file: frames_kin/core/attitude/magnus.py, old: "if d_min >= SPACING_RATIO[kk >= 5] * d_max:", new: "if True:"}
    - {file: frames_kin/core/_integrator.c, old: "if (d_min >= (kk >= 5 ? RATIO6 : RATIO4) * d_max)", new: "if (1)"}
  tests: [test/test_sampling.py::test_magnus_never_much_worse_than_exp_on_any_stamp_pattern, test/test_sampling.py::test_spacing_rule_falls_back_and_keeps_order_on_even_stamps, test/test_kernels.py::test_hot_path_is_bit_identical_to_python]
- id: magnus-spacing-min-max-swapped
  kind: sample periods that change
  why: the spacing rule read upside down (longest over shortest interval)
  edits:
    - {file: frames_kin/core/attitude/magnus.py, old: "        if d_min >= SPACING_RATIO[kk >= 5] * d_max:", new: "        if d_max >= SPACING_RATIO[kk >= 5] * d_min:"}
  tests: [test/test_sampling.py::test_magnus_never_much_worse_than_exp_on_any_stamp_pattern, test/test_sampling.py::test_spacing_rule_falls_back_and_keeps_order_on_even_stamps]
- id: gap-restart-threshold-doubled
  kind: threshold read wrongly
  why: a gap restarts integration only beyond twice max_dt
  edits:
    - {file: frames_kin/core/attitude/integrator.py, old: "if last is not None and stamp_ns - last > self._max_dt_ns and self._cdt == 0.0:", new: "if last is not None and stamp_ns - last > 2 * self._max_dt_ns and self._cdt == 0.0:"}
  tests: [test/test_integrator_thresholds.py, test/test_integrator.py::test_gap_restarts_and_time_jump_resets]
- id: time-jump-threshold-halved
  kind: threshold read wrongly
  why: a small step back taken for a time jump (reset) at half time_jump_threshold
  edits:
    - {file: frames_kin/core/attitude/integrator.py, old: "if last - stamp_ns <= self._jump_ns:", new: "if last - stamp_ns <= 0.5 * self._jump_ns:"}
  tests: [test/test_integrator_thresholds.py, test/test_integrator.py::test_gap_restarts_and_time_jump_resets]
- id: stationarity-variance-against-std
  kind: threshold read wrongly
  why: the rest period's gyro variance compared with the std limit stationarity_max_std
  edits:
    - {file: frames_kin/core/attitude/integrator.py, old: "std = [math.sqrt(max(s2 / r.n - m * m, 0.0)) for s2, m in zip(r.s2, mean)]", new: "std = [max(s2 / r.n - m * m, 0.0) for s2, m in zip(r.s2, mean)]"}
  tests: [test/test_integrator.py::test_bias_estimation_and_moving_start, test/test_integrator_thresholds.py]
- id: saturation-misses-z
  kind: threshold
  why: the z rate is not checked against max_rate
  edits:
    - {file: frames_kin/core/attitude/integrator.py, old: "if abs(wx) > mr or abs(wy) > mr or abs(wz) > mr:", new: "if abs(wx) > mr or abs(wy) > mr:"}
  tests: [test/test_integrator_thresholds.py::test_saturation_beyond_max_rate_on_every_axis, test/test_integrator.py::test_bad_sample_never_changes_the_attitude]
- id: rk4-weights
  kind: integrator
  why: RK4's weights 1-2-2-1 written 1-2-1-2
  edits:
    - {file: frames_kin/core/attitude/integrator.py, old: "out = [q[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(4)]", new: "out = [q[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + k3[i] + 2.0 * k4[i]) for i in range(4)]"}
  tests: [test/test_integrator.py::test_convergence_order]
- id: level-roll-sign
  kind: sign
  why: roll levelled from +fy
  edits:
    - {file: frames_kin/core/attitude/integrator.py, old: "return quaternion_from_euler321(math.atan2(-fy, -fz), math.atan2(fx, math.hypot(fy, fz)), yaw)", new: "return quaternion_from_euler321(math.atan2(fy, -fz), math.atan2(fx, math.hypot(fy, fz)), yaw)"}
  tests: [test/test_integrator.py::test_accelerometer_levelling]
# -- core/processing and core/config ---------------------------------------------------------------
- id: output-decimation-ignored
  kind: a node option that does nothing
  why: every accepted sample is published whatever output_decimation says
  edits:
    - {file: frames_kin/core/processing/decimation.py, old: "return n_accepted % every == 0", new: "return True"}
  tests: [test/test_output_decimation.py]
- id: output-decimation-first-kept
  kind: a node option applied wrongly
  why: the replay keeps samples 1, N+1, ... where the node publishes N, 2N, ...
  edits:
    - {file: frames_kin/core/processing/decimation.py, old: "return np.arange(every - 1, n, every)", new: "return np.arange(0, n, every)"}
  tests: [test/test_output_decimation.py]
- id: params-file-sections-reversed
  kind: overlapping params-file sections applied in the wrong order
  why: a later section no longer overrides an earlier one
  edits:
    - {file: frames_kin/core/config/params_file.py, old: "    for sect in use:", new: "    for sect in reversed(use):"}
  tests: [test/test_params_file.py, test/test_tools.py::test_bad_params_file]
- id: params-file-wildcard-needs-a-level
  kind: params file
  why: "'/**/attitude_node' no longer matches a node without a namespace"
  edits:
    - {file: frames_kin/core/config/params_file.py, old: "parts.append('(/[^/]+)*' if part == '**'", new: "parts.append('(/[^/]+)+' if part == '**'"}
  tests: [test/test_params_file.py]
- id: tf-out-sign-not-chosen
  kind: TF
  why: the /tf rotation's sign is not made w >= 0 (rows)
  edits:
    - {file: frames_kin/core/processing/tf_out.py, old: "return p, np.where(q[:, :1] < 0.0, -q, q)", new: "return p, q"}
  tests: [test/test_tf_out.py, test/test_tf.py::test_replay_writes_tf_matching_pose_enu]
- id: tf-out-child-offset-unrotated
  kind: TF
  why: the child's offset in the body added without rotating it by the attitude
  edits:
    - {file: frames_kin/core/processing/tf_out.py, old: "            r = rotate(a, bc.p)", new: "            r = bc.p"}
  tests: [test/test_tf_out.py, test/test_tf.py::test_tf_out_equals_pose_enu_and_follows_the_frame_names]
- id: aiding-status-all-lost-threshold
  kind: status
  why: the accelerometer WARN needs one more lost sample than were accepted (never)
  edits:
    - {file: frames_kin/core/processing/status.py, old: "if accepted and lost >= accepted:", new: "if accepted and lost > accepted:"}
  tests: [test/test_aiding_status.py]
- id: mounting-frame-override-ignored
  kind: a node option that does nothing
  why: imu_frame no longer overrides header.frame_id
  edits:
    - {file: frames_kin/core/processing/mounting.py, old: "    return imu_frame or header_frame", new: "    return header_frame or imu_frame"}
  tests: [test/test_node_params.py::test_runtime_changes_change_behaviour]
# -- core/frames ------------------------------------------------------------------------------------
- id: frame-tree-interp-fraction
  kind: TF
  why: the interpolation fraction measured from the later sample
  edits:
    - {file: frames_kin/core/frames/frame_tree.py, old: "f = (t - a[0]) / (b[0] - a[0])", new: "f = (b[0] - t) / (b[0] - a[0])"}
  tests: [test/test_frame_tree.py::test_interpolation_off_the_middle_against_scipy, test/test_frame_tree.py::test_interpolation_slerp_and_linear]
- id: tf-ingest-protected-static-only
  kind: TF
  why: a dynamic /tf edge may overwrite the integrator's own edge (only static ones refused)
  edits:
    - {file: frames_kin/core/frames/tf_ingest.py, old: "        if child in self.protected:", new: "        if child in self.protected and static:"}
  tests: [test/test_tf.py::test_ingest_takes_new_edges_and_refuses_what_tf2_refuses]
# -- ros/ ---------------------------------------------------------------------------------------------
- id: client-takes-a-late-reply
  kind: a client that takes a late reply to a timed-out call as the answer to the next one
  why: the response's sequence number is not compared with the call's
  edits:
    - {file: frames_kin/ros/client.py, old: "if header.request_id.sequence_number == seq:", new: "if header is not None:"}
  tests: [test/test_clients.py::test_a_late_reply_is_not_the_answer_to_the_next_call, test/test_clients.py::test_frame_client_equals_the_service_and_raises_typed_errors]
- id: listener-stale-never
  kind: client
  why: the listener's staleness check compares with max_age_s in ms
  edits:
    - {file: frames_kin/ros/client.py, old: "if t is not None and now - t > self.max_age_s:", new: "if t is not None and now - t > 1000.0 * self.max_age_s:"}
  tests: [test/test_clients.py::test_frame_listener_follows_tf_edges_and_says_when_data_is_stale]
- id: warning-throttle-inverted
  kind: warning throttling inverted
  why: a reason logged less than period ago is logged again, later ones are held back
  edits:
    - {file: frames_kin/ros/health.py, old: "if last is not None and now - last < self._period:", new: "if last is not None and now - last >= self._period:"}
  tests: [test/test_health.py, test/test_node.py::test_bad_input_counted_and_node_alive]
- id: refusal-throttle-inverted
  kind: warning throttling inverted
  why: gathered TF refusals go out only within period of the last WARN
  edits:
    - {file: frames_kin/ros/health.py, old: "if not self._pending or (self._last is not None and now - self._last < self._period):", new: "if not self._pending or (self._last is not None and now - self._last >= self._period):"}
  tests: [test/test_health.py, test/test_tf.py::test_bad_tf_is_rejected_counted_and_the_node_goes_on]
- id: no-data-timeout-doubled
  kind: threshold read wrongly
  why: "'no IMU data' only after twice no_data_timeout"
  edits:
    - {file: frames_kin/ros/health.py, old: "if since_last_s > no_data_timeout:", new: "if since_last_s > 2.0 * no_data_timeout:"}
  tests: [test/test_health.py, test/test_node.py::test_every_diagnostics_value]
- id: frequency-tolerance-doubled
  kind: threshold read wrongly
  why: the low frequency limit uses twice the tolerance
  edits:
    - {file: frames_kin/ros/health.py, old: "lo, hi = target_hz * (1 - tolerance), target_hz * (1 + tolerance)", new: "lo, hi = target_hz * (1 - 2 * tolerance), target_hz * (1 + tolerance)"}
  tests: [test/test_health.py, test/test_diag_frequency.py]
- id: pump-newest-first
  kind: node
  why: a burst is handed over newest message first across topics
  edits:
    - {file: frames_kin/ros/pump.py, old: "s = min(heads, key=lambda k: heads[k][0]) if len(heads) > 1 else next(iter(heads))", new: "s = max(heads, key=lambda k: heads[k][0]) if len(heads) > 1 else next(iter(heads))"}
  tests: [test/test_pump.py::test_two_topics_are_handed_over_in_publication_order]
- id: tf-bridge-yield-timeout-never
  kind: TF
  why: the /tf edge another node publishes is never given back after tf_yield_timeout
  edits:
    - {file: frames_kin/ros/tf_bridge.py, old: "if self.other is not None and now - self.other[1] >= self.timeout:", new: "if self.other is not None and now - self.other[1] >= 1e9 * self.timeout:"}
  tests: [test/test_robot_tf.py::test_a_localiser_stops_the_nodes_edge_and_tf_keeps_one_parent]
# -- tools/ -------------------------------------------------------------------------------------------
- id: regress-rms-is-a-mean
  kind: suite runner figures
  why: the RMS figure computed as the mean error
  edits:
    - {file: frames_kin/tools/compare.py, old: "'rms_deg': float(math.sqrt(np.mean(err_deg ** 2)))", new: "'rms_deg': float(np.mean(err_deg))"}
  tests: [test/test_regress.py::test_figures_in_the_json_and_junit_are_numpys_on_the_cases_errors]
- id: regress-report-only-truth-cases
  kind: suite runner figures
  why: --report plots only the cases with a truth topic, not those with --compare
  edits:
    - {file: frames_kin/tools/regress/cli.py, old: "if '--compare' in d['argv'] or '--truth-topic' in d['argv']:", new: "if '--truth-topic' in d['argv']:"}
  tests: [test/test_regress.py::test_suite_junit_json_and_report]
- id: regress-dead-process-reused
  kind: suite runner
  why: a dead case process is given the next case
  edits:
    - {file: frames_kin/tools/regress/case.py, old: "if w is None or not w.proc.is_alive():", new: "if w is None:"}
  tests: [test/test_regress.py::test_a_dead_case_process_is_replaced]
- id: compare-at-past-the-end
  kind: tools
  why: an --at time past the last compared sample is reported at the last one
  edits:
    - {file: frames_kin/tools/compare.py, old: "        if target > t_s[-1]:", new: "        if target > t_s[-1] + 1e9:"}
  tests: [test/test_tools.py::test_bad_options_exit_2_before_writing_anything, test/test_tools.py::test_readme_main_job_demo]

# -- the heading loop's integral term (aiding._heading_bias and its C twin; issue 32 item 3) -------
- id: heading-bias-sign
  kind: integrator (bias) sign
  why: the vertical bias moves with the disagreement instead of against it (a positive feedback)
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "step = -e * dt / (T * T) * min(pv / (s0 * s0), 1.0)", new: "step = e * dt / (T * T) * min(pv / (s0 * s0), 1.0)"}
    - {file: frames_kin/core/_filter.c, old: "double step = -e * dt / (T * T) * PMIN(pv / (s0 * s0), 1.0);", new: "double step = e * dt / (T * T) * PMIN(pv / (s0 * s0), 1.0);"}
  tests: [test/test_aiding_heading_bias.py]
- id: heading-bias-unclipped
  kind: threshold read wrongly
  why: the disagreement is not clipped, so a disturbance's first fields are learned as bias
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "e = min(max(g.last_disagreement, -HEADING_BIAS_CLIP), HEADING_BIAS_CLIP)", new: "e = g.last_disagreement"}
    - {file: frames_kin/core/_filter.c, old: "double e = PMIN(PMAX(g->last_dis, -HEADING_BIAS_CLIP), HEADING_BIAS_CLIP);", new: "double e = g->last_dis;"}
  tests: [test/test_aiding.py::test_a_magnetic_disturbance_is_rejected]
- id: heading-bias-at-any-rate
  kind: filter branch
  why: the bias is learned in fast motion too, where the disagreement is the tilt error under the dip
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "mh.AXES_MIN_RATE <= gyro_lp_norm < HEADING_BIAS_MAX_RATE):", new: "mh.AXES_MIN_RATE <= gyro_lp_norm):"}
    - {file: frames_kin/core/_filter.c, old: "!(AXES_MIN_RATE <= gyro_lp_norm && gyro_lp_norm < HEADING_BIAS_MAX_RATE))", new: "!(AXES_MIN_RATE <= gyro_lp_norm))"}
  tests: [test/test_aiding_heading_bias.py]
- id: heading-bias-full-gain-after-rest
  kind: covariance ignored
  why: the gain does not shrink with what a rest measured of the bias
  edits:
    - {file: frames_kin/core/attitude/aiding.py, old: "step = -e * dt / (T * T) * min(pv / (s0 * s0), 1.0)", new: "step = -e * dt / (T * T)"}
    - {file: frames_kin/core/_filter.c, old: "double step = -e * dt / (T * T) * PMIN(pv / (s0 * s0), 1.0);", new: "double step = -e * dt / (T * T);"}
  tests: [test/test_aiding_heading_bias.py]
- id: axes-check-at-rest
  kind: threshold read wrongly
  why: the axes comparison runs at rest, where the heading's jitter and the levelling transient are noise
  edits:
    - {file: frames_kin/core/attitude/mag_heading.py, old: "if self._yaw is not None and gyro_lp_norm >= AXES_MIN_RATE:", new: "if self._yaw is not None:"}
    - {file: frames_kin/core/_filter.c, old: "if (g->has_yaw && gyro_lp_norm >= AXES_MIN_RATE) {", new: "if (g->has_yaw) {"}
  tests: [test/test_mag_heading.py]
