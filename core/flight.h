/* Flight-dynamics model builders: the aircraft short-period approximation and the MIL-spec
 * atmospheric turbulence shaping filters (Dryden, von Karman; MIL-F-8785C, MIL-HDBK-1797).
 * Units: feet, feet per second, seconds, radians. DOMAIN.md gives every formula. */
#ifndef LTI_CORE_FLIGHT_H
#define LTI_CORE_FLIGHT_H

#include "core/core.h"
#include "core/model.h"

typedef struct core_short_period {
    double u0;          /* trim airspeed, ft/s (> 0) */
    double Z_alpha;     /* ft/s^2 */
    double M_alpha;     /* 1/s^2 */
    double M_alpha_dot; /* 1/s */
    double M_q;         /* 1/s */
    double Z_delta_e;   /* ft/s^2 */
    double M_delta_e;   /* 1/s^2 */
} core_short_period;

/* States alpha, q; inputs w_g, q_g, delta_e; outputs alpha, q (C = I, D = 0), named, into
 * *out (overwritten; freed with core_ss_free; zeroed on error). CORE_EINVAL for u0 <= 0 or
 * non-finite derivatives, CORE_ENOMEM. */
int core_short_period_ss(const core_short_period *sp, core_ss *out);

typedef enum core_turb_model { CORE_TURB_DRYDEN = 0, CORE_TURB_VON_KARMAN } core_turb_model;
typedef enum core_turb_spec { CORE_TURB_8785C = 0, CORE_TURB_1797 } core_turb_spec;
typedef enum core_turb_component {
    CORE_TURB_U = 0, CORE_TURB_V, CORE_TURB_W, CORE_TURB_P, CORE_TURB_Q, CORE_TURB_R
} core_turb_component;
typedef enum core_turb_severity {
    CORE_TURB_LIGHT = 0, CORE_TURB_MODERATE, CORE_TURB_SEVERE
} core_turb_severity;

typedef struct core_turbulence {
    core_turb_model model;
    core_turb_spec spec;
    core_turb_component component;
    double V;      /* airspeed, ft/s (> 0) */
    double sigma;  /* rms intensity of the component's linear velocity, ft/s (for p: sigma_w,
                      q: sigma_w, r: sigma_v) */
    double L;      /* scale length, ft (for p and q: L_w; for r: L_v) */
    double b;      /* wing span, ft (needed for p, q, r) */
} core_turbulence;

/* Scale lengths and intensities from altitude and severity (DOMAIN.md): below 1000 ft the
 * low-altitude formulas with W20 (kt), at and above 2000 ft L = 1750 (Dryden) or 2500 ft (von
 * Karman) and sigma from the MIL-F-8785C exceedance table, linear interpolation between.
 * Writes sigma and L of the given component into *sigma, *L. W20_kt <= 0 means the severity's
 * default (15, 30, 45 kt). sigma_w = 0.1 W20 keeps W20's unit (kt) and is returned in ft/s.
 * Above the table's last altitude (80000 ft) its last value is held. With CORE_TURB_1797 the
 * L returned for v, w, p, q, r is the handbook's (half of 8785C's).
 * CORE_EINVAL for altitude_ft <= 0 or non-finite, or an unknown enum. */
int core_turbulence_scales(core_turb_model model, core_turb_spec spec,
                           core_turb_component component, double altitude_ft,
                           core_turb_severity severity, double W20_kt, double *sigma,
                           double *L);

/* The shaping filter as a transfer function into *out (overwritten; freed with core_tf_free;
 * zeroed on error), driven by white noise of one-sided level 1, so that |H(jw)|^2 is the
 * temporal PSD. CORE_EINVAL for V <= 0, sigma < 0, L <= 0, or b <= 0 where the component
 * needs it; CORE_ENOMEM. */
int core_turbulence_tf(const core_turbulence *t, core_tf *out);

/* The exact (irrational for von Karman) temporal PSD of the component at w rad/s,
 * one-sided per rad/s: Phi(w) = Phi_spatial(w / V) / V. For Dryden it equals |H(jw)|^2.
 * Returns NaN for arguments core_turbulence_tf would reject. */
double core_turbulence_psd_exact(const core_turbulence *t, double w);

#endif
