"""The paper's own results, drawn on our figures beside ours (Zhang, Ma & Lin, Materials 2025, 18, 520)."""

#: Fig. 9: response time of the electromechanical mechanism, 0 -> 18 deg (s).
STEP_RESPONSE_TIME_S = 0.06
#: Fig. 10: -3 dB cutoffs, electromechanical / valve-controlled (Hz).
CUTOFF_EM_HZ = 5.9
CUTOFF_VALVE_HZ = 2.65
#: Figs 12-13: switching overshoot without / with stiffness compensation (% of the 36 deg move).
SWITCHING_OVERSHOOT_PCT = 31.8
SWITCHING_OVERSHOOT_COMPENSATED_PCT = 1.9
