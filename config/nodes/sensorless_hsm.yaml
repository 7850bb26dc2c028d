# Generated from scenario H1 by motor_drive_suite --write-params.
/**:
  ros__parameters:
    run:
      name: H1
      description: HSM start-up 0 -> 1000 rpm, speed PI cascade of Table 7.2, sensorless
      duration: 0.12
      seed: 71
      x0: 0.0
      estimate_offset: 0.0
      upset_at: -1.0
      upset_angle: 0.0
    motor:
      kind: hybrid_stepper
      name: Sonceboz 6600-20
      R: 0.5
      L: 0.00126
      K_m: 0.099
      K_f: 0.00032
      K_C: 0.035
      cogging_phase: 0.0
      J: 3.0e-05
      pole_pairs: 50
    inverter:
      T_s: 4.0e-05
      u_dc: 40.0
      voltage_margin: 0.95
      substeps: 4
    sensor:
      noise_std: 0.05
      adc_bits: 12
      adc_full_scale: 10.0
      encoder_resolution: 0.0
      encoder_speed_window: 16
    load:
      constant: 0.0
      spring_F0: 0.0
      spring_k: 0.0
      spring_x0: 0.0
      table_position:
      - 0.0
      - 1.0
      table_force:
      - 0.0
      - 0.0
      viscous: 0.0
      coulomb: 0.0
      coulomb_v_eps: 0.001
      static: 0.0
      stribeck_v: 0.05
      negative_factor: 1.0
      stiction: false
      step_time: -1.0
      step_peak: 0.0
      step_level: 0.0
      step_rise: 0.0005
      step_decay: 0.001
    ekf:
      R1:
      - 15.0
      - 15.0
      - 0.0001
      - 1.0e-05
      - 1.0e-06
      R2:
      - 0.05
      - 0.05
      convention: L
      implementation: fast
      model: stator_frame
      discretisation: euler
      estimate_resistance: false
      resistance_std: 3.0
      resistance_walk: 150.0
      resistance_walk_homing: 150.0
      inverter_drop: 0.0
      inverter_fade: 0.1
      load_walk_moving: 0.0
      load_walk_friction_run: 0.0
      load_walk_speed: 0.05
    monitor:
      innovation_max: 1.0
      innovation_samples: 250
      v_max: 500.0
      travel_margin: 0.01
      observable_speed: 3.0
      angle_bound: 74.0
      angle_bound_speed: 0.0
    controller:
      Q1:
      - 62.1
      - 242000.0
      Q2: 1.0
      i_max: 4.0
      current_bandwidth: 3000.0
      e_freeze: 8.0
      hold_current: 1.5
      hold_window: 0.002
      feedback: estimate
      load_feedforward: false
      design: pi_speed
      speed:
        current_kp: 20.0
        current_ki: 0.04
        speed_kp: 0.005
        speed_ki: 8.0e-06
        current_freeze: 2.0
        speed_freeze: 10000.0
        psi: 0.0
      pid:
        design: iii
        friction_compensation: false
        bandwidth: 125.66370614359172
        k_w: 0.02
        speed_source: estimate
        derivative_cutoff: 1884.9555921538758
        fc_magnitude: 0.015
        fc_speed: 1.0
        fc_threshold: 2.0
        current_bandwidth: 6283.185307179586
        decoupling: true
      field_hold:
        enabled: false
        settle_time: 0.02
        window: 0.0001
        speed: 0.005
        move_speed: 0.01
        current: 1.5
        position_std: 2.0e-05
        friction: 0.0
        dither: 2.5
        dither_frequency: 50.0
        dither_time: 0.5
        dither_current: 0.0
      microstep:
        enabled: false
        below: 40.0
        hysteresis: 10.0
        current: 2.0
        damping: 0.03
        angle_std: 30.0
    reference:
      kind: step
      positions:
      - 0.0
      - 104.72
      t_start: 0.0
      period: 0.1
      v_max: 1.0
      a_max: 20.0
      amplitude: 1.0
      omega: 10.0
      file: ''
    model_error:
      L: 1.0
      R: 1.0
      K_m: 1.0
      K_f: 1.0
      m: 1.0
      T_s: 1.0
      K_C: 1.0
    plant:
      R: 1.0
      L: 1.0
      K_m: 1.0
      K_f: 1.0
      m: 1.0
      thermal:
        enabled: false
        T_initial: 20.0
        T_ambient: 20.0
        T_ref: 20.0
        alpha: 0.00393
        heat_capacity: 60.0
        thermal_resistance: 1.85
      dead_time: 0.0
      device_drop: 0.0
      dead_time_current: 0.05
      current_offset:
      - 0.0
      - 0.0
      - 0.0
      current_gain:
      - 1.0
      - 1.0
      - 1.0
      ripple_amplitude: 0.0
      ripple_period: 0.0
      ripple_phase: 0.0
      core_loss_resistance: 0.0
    startup:
      method: pulses
      table: etel_ild_06-030.csv
      frequency: 350000.0
      i_hat: 0.01
      measurement_time: 0.001
      min_polarity_margin: 1.5
      max_spread_deg: 15.0
      mam_seed: 0
      current_calibration: 0.0
      bridge_identification: 0.0
      bridge_identification_levels:
      - 0.25
      - 0.5
      - 1.0
      - 2.0
      bridge_identification_inductance_tolerance: 0.2
      bridge_identification_turn: 0.0
      bridge_identification_turn_current: 0.0
      bridge_identification_turn_time: 0.5
      homing: false
      homing_speed: 0.2
      homing_current: 1.5
      homing_timeout: 4.0
      homing_stall_load: 0.5
      homing_hold: 0.0
      friction_identification: 0.0
      friction_identification_speeds:
      - 0.1
      - 0.05
      redetect: false
      redetect_attempts: 5
      pulse_estimate: table
      pulse_table: sonceboz_6600_20.csv
      pulse_voltage: 40.0
      pulse_time: 0.0001
      pulse_slot: 0.001
      redetect_delay: 0.1
    mam:
      L_e: 2.0e-06
      imbalance:
      - 1.2e-06
      - -8.0e-07
      - 5.0e-07
      irregularity: 0.15
      first_harmonic: 0.08
      polarity: 0.25
      offset: 0.02
      noise_std: 0.0002
      f_resonance: 350000.0
      damping: 0.35
      f_highpass: 40000.0
      magnet_seed: 7
    pulses:
      magnet_flux: 0.0012
      saturation_flux: 0.008
      remanence: 0.00045
      spread: 0.1
      angle_spread: 5.5
      noise_std: 0.01
      saturation_current: 9.5
      spread_seed: 11
    mrps:
      enabled: false
      name: MRPS (Zhou 2018)
      offset: 5.0
      amplitudes:
      - 0.35
      - 0.25
      - 0.06
      - 0.15
      - 0.03
      - 0.02
      - 0.02
      - 0.015
      - 0.01
      - 0.01
      extra_orders:
      - 12.0
      - 16.0
      extra_amplitudes:
      - 0.008
      - 0.006
      noise_std: 0.02
      bits: 14
      phase_seed: 17
      failure: none
      failure_time: 0.0
    position_sensor:
      source: none
      lrhc_file: ''
      lrhc_order: 10
      std: 0.003
      emf_std: 0.316
      emf_cutoff: 4.0
      cross_check: 0.0
      stuck_time: 0.02
      stuck_speed: 2.0
    dc_alignment:
      current: 2.0
      angle_1: 1.5707963267948966
      angle_2: 0.0
      step_time: 1.5
      ramp_time: 0.2
      current_bandwidth: 3000.0
/**/inverter_sim:
  ros__parameters:
    use_sim_time: false
    node:
      mode: lockstep
      realtime_rate: 1000.0
      autostart: true
      recorder: false
      require_standstill: true
/**/ekf_estimator:
  ros__parameters:
    use_sim_time: true
    node:
      recorder: false
      require_standstill: true
/**/position_controller:
  ros__parameters:
    use_sim_time: true
    node:
      recorder: false
/**/standstill_detector:
  ros__parameters:
    use_sim_time: true
    node:
      recorder: false
      detect_on_start: true
      result_readers: 2
