"""Parameters of the navigation filter (``position = "model"``), declared with unit and range.

The vehicle-model numbers are the fit of ``lab/src/rovnav_lab/calibrate_nav.py`` on the
simulator (seed 0, tether slack); refit them for a real vehicle (docs/operator-guide.md,
"Calibrating the navigation model"). The noise terms are physical error sources (below), sized
so that the position sigma is honest on seeded lawnmower runs (``lab/src/rovnav_lab/nees.py``,
``lab/src/rovnav_lab/navtable.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from rovnav.config import param
from rovnav.errors import ConfigError

from rovnav_estimator.navfilter.ekf import NavNoise
from rovnav_estimator.navfilter.vehicle_model import VehicleModel


@dataclass
class NavFilterParams:
    position: str = param(
        "thesis", choices=("thesis", "model"),
        help="horizontal position: 'thesis' = surge dead reckoning (scale x mean thrust along "
             "the yaw, sigma from position_sigma_growth); 'model' = the navigation filter "
             "(position, velocity through the water, current; optional DVL/USBL aiding)")
    nav_m_surge_kg: float = param(5.54, unit="kg", min=0.1, max=100.0,
                                  help="surge inertia m_u: mass plus added mass (fixed, not fitted)")
    nav_m_sway_kg: float = param(9.656, unit="kg", min=0.1, max=100.0, help="sway inertia m_v")
    nav_xu: float = param(0.9505, unit="N s/m", min=0.0, max=100.0, help="linear surge damping")
    nav_xuu: float = param(6.044, unit="N s^2/m^2", min=0.0, max=500.0,
                           help="quadratic surge damping")
    nav_yv: float = param(5.872, unit="N s/m", min=0.0, max=100.0, help="linear sway damping")
    nav_yvv: float = param(30.75, unit="N s^2/m^2", min=0.0, max=500.0,
                           help="quadratic sway damping")
    nav_thrust_max_n: float = param(5.642, unit="N", min=0.0, max=100.0,
                                    help="one horizontal thruster at full forward command")
    nav_reverse_ratio: float = param(0.463, min=0.0, max=1.0,
                                     help="reverse / forward thrust for the same |command|")
    nav_tether_enabled: bool = param(True, help="model the tether's drag on the vehicle")
    nav_tether_paid_out_m: float = param(
        0.0, unit="m", min=0.0, max=500.0,
        help="tether paid out; the deployed length is max(this, distance to the deployment "
             "point at the origin)")
    nav_tether_diameter_m: float = param(0.0075, unit="m", min=0.001, max=0.05)
    nav_tether_normal_drag: float = param(1.2, min=0.0, max=3.0,
                                          help="tether normal drag coefficient C_n")
    # --- noise (what the model does not know), each term a physical error source --------------
    # The errors of a calibrated model are persistent, not white: a speed scale or heading
    # offset moves the position by a fraction of the distance, a wrong inertia mis-times every
    # acceleration, an unknown current moves it by c t. Each gets its own term, scaled by what
    # excites it, so the sigma grows while the vehicle moves or accelerates and not while it
    # hovers. Checked on the simulator with python -m rovnav_lab.navtable (coverage within
    # 1 / 2 sigma against the 2-D Gaussian's 39 % / 86 %; services/estimator/README.md).
    nav_q_position_m2_s: float = param(
        1e-5, unit="m^2/s", min=0.0, max=1000.0,
        help="white position noise whatever the speed (waves, the tether's jerks); none at rest")
    nav_q_surge_m2_s3: float = param(1e-4, unit="m^2/s^3", min=0.0, max=1000.0,
                                     help="process noise on surge (thrust/damping model error)")
    nav_q_sway_m2_s3: float = param(1e-4, unit="m^2/s^3", min=0.0, max=1000.0,
                                    help="process noise on sway")
    # Persistent errors displace a moving vehicle by a fraction of the distance it flies, each
    # held for as long as the error lasts: a random walk on position of density
    # 2 tau (sigma |V|)^2 in its own direction, growing with distance flown rather than with
    # time (nothing while hovering).
    # - Heading: the attitude filter's slow yaw error (compass deviation, the ESKF's wander)
    #   rotates the velocity and moves the vehicle *across* it. A DVL measures velocity in the
    #   body frame, so it does not remove this one: it then acts on the velocity over ground.
    # - Speed: "velocity from thrust" (the vehicle model's fit) is wrong in scale, moving the
    #   vehicle *along* its velocity through the water, and in sway (the crab in turns and
    #   with the tether), moving it *across*. A DVL bottom track measures the velocity over
    #   ground, both axes, so while its fixes are taken these two are left out (the DVL's own
    #   noise is in its measurement); nav_dvl_aid_timeout_s after the last one they are back.
    # Sized on navtable's runs (seeds 0-2, 10 min of lawnmower, calm): without aiding the
    # error across the track is 0.21 m RMS, with a DVL 0.10 m (the sway error gone, the
    # heading's left), so about a fifth of the across variance is the heading's; along it
    # 0.19 m, with a DVL 0.08 m. Heading and sideslip add up, across, to the 0.004 of one
    # isotropic term that the calm still-water runs support (0.0018^2 + 0.00357^2 = 0.004^2).
    # A real vehicle's fit is rarely better than a few percent and a real compass has a
    # deviation: raise these with calibrate_nav's residuals (docs/operator-guide.md).
    nav_heading_error_rad: float = param(
        0.0018, unit="rad", min=0.0, max=0.5,
        help="slow heading error, 1-sigma: moves the vehicle across its velocity")
    nav_heading_error_time_s: float = param(10.0, unit="s", min=0.0, max=3600.0,
                                            help="how long the heading error persists")
    nav_speed_scale_error_frac: float = param(
        0.004, min=0.0, max=1.0,
        help="velocity-from-thrust scale error, 1-sigma fraction: moves the vehicle along its "
             "velocity through the water; left out while DVL bottom track aids")
    nav_sideslip_error_frac: float = param(
        0.00357, min=0.0, max=1.0,
        help="the model's sway (crab) error, 1-sigma fraction of the speed: moves the vehicle "
             "across its velocity through the water; left out while DVL bottom track aids")
    nav_speed_error_time_s: float = param(
        10.0, unit="s", min=0.0, max=3600.0,
        help="how long the model's speed errors (scale, sideslip) persist")
    nav_dvl_aid_timeout_s: float = param(
        1.0, unit="s", min=0.0, max=60.0,
        help="after the last DVL bottom-track velocity taken, the model's speed errors are back "
             "in the process noise (a DVL that stops returning fixes does not leave P small)")
    # The surge inertia m_u is fixed, not fitted, and the thrusters' own lag is not modelled:
    # the transients after a thrust change (starts, stops, turns) are where the model is worst
    # (on the simulator 5 % of the distance of a start, 0.2 m in its first 15 s, against
    # 0.35 % along a leg). White noise on u, v of accel_error_frac x the modelled acceleration,
    # lasting the damping's time constant, puts that into the sigma only while it happens.
    nav_accel_error_frac: float = param(
        0.1, min=0.0, max=1.0,
        help="error of the modelled acceleration (inertia, surge lag), a fraction of it")
    # Tides and eddies change a current over tens of minutes: 1e-6 m^2/s^3 lets it wander
    # 0.025 m/s in 10 min (what keeps a DVL- or USBL-estimated current able to follow).
    nav_q_current_m2_s3: float = param(1e-6, unit="m^2/s^3", min=0.0, max=1000.0,
                                       help="random-walk density of the water current")
    # Without a DVL or USBL nothing observes the current (the IMU cannot tell water moving
    # from still water), so this prior *is* the position uncertainty after a minute: sigma
    # grows as sigma0 t. The current of a given site is one draw from it, so on one site the
    # ratio error/sigma settles at |c| / sigma0 and stays: coverage there says how typical the
    # site is, and only over many sites is it 39 % / 86 %. 0.15 m/s per axis (2-D RMS 0.21 m/s,
    # median 0.18 m/s, 10 % of sites above 0.32 m/s): harbours, rivers and tidal coasts where a
    # 1.3 m/s mini-ROV still makes way; at 0.1 m/s a 0.18 m/s current was a 1.8-sigma event
    # and the sigma half the error. Tell the filter the site: 0 for a tank or still water (then
    # the sigma is the model's alone), a measured current's size otherwise.
    nav_current_sigma0_m_s: float = param(
        0.15, unit="m/s", min=0.0, max=2.0,
        help="prior 1-sigma of the current per axis (unobservable without aiding: say what "
             "the site may have)")
    nav_period_s: float = param(0.02, unit="s", min=0.0, max=0.2,
                                help="navigation filter prediction period (0: every sample)")
    nav_gate_chi2: float = param(13.8, min=1.0, max=1000.0,
                                 help="innovation gate on y' S^-1 y (2 dof: 13.8 = 99.9 %)")
    nav_history_s: float = param(5.0, unit="s", min=0.0, max=60.0,
                                 help="oldest measured_t an aiding measurement may have")
    nav_max_consecutive_rejects: int = param(
        5, min=1, max=1000, help="gated fixes in a row after which the filter widens and takes one")
    dvl_min_sigma_m_s: float = param(0.01, unit="m/s", min=1e-4, max=1.0,
                                     help="floor on the DVL's figure of merit")

    def check_nav(self) -> None:
        for f in fields(NavFilterParams):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ConfigError(f"{f.name} must be finite, got {value!r}")

    def vehicle_model(self) -> VehicleModel:
        return VehicleModel(
            m_surge_kg=self.nav_m_surge_kg, m_sway_kg=self.nav_m_sway_kg, xu=self.nav_xu,
            xuu=self.nav_xuu, yv=self.nav_yv, yvv=self.nav_yvv,
            thrust_max_n=self.nav_thrust_max_n, reverse_ratio=self.nav_reverse_ratio,
            tether_diameter_m=self.nav_tether_diameter_m,
            tether_normal_drag=self.nav_tether_normal_drag,
            tether_paid_out_m=self.nav_tether_paid_out_m, tether_enabled=self.nav_tether_enabled)

    def nav_noise(self) -> NavNoise:
        return NavNoise(q_position_m2_s=self.nav_q_position_m2_s,
                        q_surge_m2_s3=self.nav_q_surge_m2_s3, q_sway_m2_s3=self.nav_q_sway_m2_s3,
                        q_current_m2_s3=self.nav_q_current_m2_s3,
                        current_sigma0_m_s=self.nav_current_sigma0_m_s,
                        heading_error_rad=self.nav_heading_error_rad,
                        heading_error_time_s=self.nav_heading_error_time_s,
                        speed_scale_error_frac=self.nav_speed_scale_error_frac,
                        sideslip_error_frac=self.nav_sideslip_error_frac,
                        speed_error_time_s=self.nav_speed_error_time_s,
                        accel_error_frac=self.nav_accel_error_frac)
