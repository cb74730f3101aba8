"""Parameters of the Search-Approach-Grasp mission (paper Sec. III). Lengths in H [m].

The defaults are the robot's behaviour in every world: a scenario describes the world and the
task, not the robot. Where a number used to be tuned per scenario, the robot now decides it
from what it senses (``None`` below): the grasp depth from the object's apparent width in the
depth image, the lift from the grasp's height. A number set here (or with ``--set``) fixes it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from sag_app.config import param


class SearchLaw(enum.Enum):
    """How the Search steers the camera along its path (``mission.search_law``)."""

    LOOK_AT = "look_at"  # the look-at law on the wrist joints (control/look_at.py), shipped
    EQ7 = "eq7"  # the paper: end-effector Cartesian impedance (eq. 7) to the pointing target


@dataclass(frozen=True)
class ObstacleParams:
    """The ``[mission.obstacles]`` table: the obstacle map the robot builds from its depth
    images, and the guard that keeps its footprint off what the map holds
    (:mod:`sag_app.mission.obstacle_map`)."""

    enabled: bool = param(True, doc="map obstacles and keep the body clear of them")
    cell_m: float = param(0.05, lo=0.01, hi=0.5, doc="grid cell [m]")
    extent_m: float = param(12.0, lo=2.0, hi=100.0, doc="the grid covers |x|, |y| below this [m]")
    min_height_m: float = param(0.08, lo=0.0, hi=1.0, doc="a point above the floor by this is an "
                                "obstacle [m]")  # fmt: skip
    max_height_m: float = param(1.5, lo=0.1, hi=3.0, doc="... and below this [m]")
    floor_height_m: float = param(
        0.04, lo=0.0, hi=0.5, doc="a point below this sees free floor [m]"
    )
    occupied_evidence: int = param(3, lo=1, hi=100, doc="a cell is occupied from this evidence")
    max_evidence: int = param(8, lo=1, hi=1000, doc="evidence saturates here (forgetting time)")
    target_clear_m: float = param(
        0.35,
        lo=0.0,
        hi=2.0,
        doc="points this close to the target (it and its support) are not obstacles [m]",
    )
    body_front_m: float = param(
        0.72, lo=0.1, hi=2.0, doc="the robot's footprint ahead of the base origin [m]"
    )
    body_rear_m: float = param(
        0.72, lo=0.1, hi=2.0, doc="the robot's footprint behind the base origin [m]"
    )
    body_half_width_m: float = param(
        0.40, lo=0.1, hi=2.0, doc="the robot's footprint half-width [m]"
    )
    margin_m: float = param(0.10, lo=0.0, hi=1.0, doc="clearance kept around the footprint [m]")
    dock_front_m: float | None = param(
        0.60,
        lo=0.1,
        hi=2.0,
        doc="the footprint's front for the last steps into a grasp the guard stood out of "
        "reach: the legs' and trunk's own front (0.58 m standing, 0.574 m trotting) [m]; "
        "none = out of reach at once",
    )
    horizon_s: float = param(0.6, lo=0.05, hi=5.0, doc="the walk's look-ahead [s]")


@dataclass(frozen=True)
class MissionParams:
    """Search path, approach and grasp settings (the paper gives none of these numbers)."""

    tree: str = param("trees/sag.xml", doc="BehaviorTree.CPP v4 XML of the mission")
    end_after_success_s: float | None = param(
        3.0,
        lo=0.0,
        hi=600.0,
        doc="end the run this long after success, once the tree is done; none = full duration",
    )
    search_radius: float = param(0.28, lo=0.05, hi=0.6, doc="wrist circle radius [m]")
    search_height: float = param(0.82, lo=0.3, hi=1.2, doc="wrist point height in H [m]")
    search_limit_deg: float = param(125.0, lo=30.0, hi=170.0, doc="|angle| of A and B [deg]")
    circle_offset_deg: float = param(
        40.0,
        lo=-90.0,
        hi=90.0,
        doc="Approach: wrist point this far right of the object's bearing on its circle (keeps "
        "J6, the wrist's singularity, away from 0) [deg], for an object 0.6 m or more below "
        "the shoulder; 0 = the paper's point",
    )
    circle_offset_level_deg: float = param(
        70.0,
        lo=-90.0,
        hi=90.0,
        doc="the offset for an object at the shoulder's height and above (linear in between: "
        "the wrist moves the image up at its rated speed there) [deg]",
    )
    arc_speed: float = param(0.6, lo=0.05, hi=3.0, doc="wrist angular speed on the arc [rad/s]")
    look_depression_deg: float = param(30.0, lo=-30.0, hi=80.0, doc="camera below horizon [deg]")
    search_law: SearchLaw = param(
        SearchLaw.LOOK_AT, doc="camera steering of the Search: look_at, or eq7 (the paper)"
    )
    approach_look: bool = param(
        True,
        doc="the Approach's first step points the camera at the estimate by the look-at law "
        "while the object has gone unseen for 0.15 s (false: the image law throughout, the paper)",
    )
    look_at_the_way: bool = param(
        True,
        doc="before the Approach walks, the camera looks at the floor the body will cover "
        "first where the map has not seen it, after a turn to a new heading or near a mapped "
        "obstacle (false: the walk starts at once, the paper)",
    )
    front_pan_deg: float = param(
        45.0,
        lo=0.0,
        hi=90.0,
        doc="camera pan across the front first while the object was never seen, ±deg; 0 = off",
    )
    front_depression_deg: float = param(
        10.0, lo=-30.0, hi=80.0, doc="camera below horizon during the front pan [deg]"
    )
    scan_deg: float = param(55.0, lo=0.0, hi=120.0, doc="backward EE scan beyond A/B [deg]")
    scan_depressions_deg: tuple[float, float] = param((20.0, 40.0), lo=-30.0, hi=80.0)
    scan_speed: float = param(0.8, lo=0.05, hi=3.0, doc="EE scan angular speed [rad/s]")
    wr_speed: float = param(0.25, lo=0.01, hi=2.0, doc="max speed of the wrist reference [m/s]")
    prepare_wr_speed: float = param(0.06, lo=0.01, hi=1.0, doc="wrist speed, grasp prep [m/s]")
    wr_to_ee: float = param(0.288, lo=0.05, hi=0.5, doc="wrist point to end-effector [m]")
    seen_max_age_s: float = param(0.6, lo=0.05, hi=5.0, doc="object counts as visible [s]")
    walk_speed: float = param(0.3, lo=0.05, hi=0.8, doc="approach walking speed [m/s]")
    yield_to_wrist: tuple[float, float] = param(
        (0.25, 1.0),
        lo=0.0,
        hi=10.0,
        doc="while the wrist servo asks for more than its rate bound, the base walks and turns "
        "at (bound / asked), at least the first number, and recovers at the second [1/s]; "
        "[1, 0] = never slowed",
    )
    losses_to_switch: int = param(
        2, lo=1, hi=10, doc="Approach losses after which the next Approach changes strategy"
    )
    careful_walk_speed: float = param(
        0.15, lo=0.05, hi=0.8, doc="walking speed of the changed strategy [m/s]"
    )
    careful_wr_speed: float = param(
        0.12, lo=0.01, hi=2.0, doc="wrist reference speed of the changed strategy [m/s]"
    )
    grasp_wr_reach: float = param(
        0.55, lo=0.3, hi=0.68, doc="shoulder-WR distance planned for the grasp [m]"
    )
    min_standoff: float = param(0.10, lo=0.0, hi=0.5, doc="least EE-object, preparing [m]")
    pitch_gain: float = param(1.0, lo=0.0, hi=1.0, doc="fraction of eq. 14 applied (1 = paper)")
    pitch_limit: float = param(
        0.30, lo=0.0, hi=0.4, doc="|base pitch| the standing legs allow [rad] (rear HFE limit)"
    )
    grasp_dip_deg: float = param(
        0.0, lo=0.0, hi=80.0, doc="least dip of the grasp approach [deg]; 0 = WR at object height"
    )
    grasp_dip_max_deg: float = param(
        45.0, lo=0.0, hi=80.0, doc="most dip, where the object's height is out of reach [deg]"
    )
    reach_turns_deg: tuple[float, float, float] = param(
        (0.0, 45.0, -45.0),
        lo=-90.0,
        hi=90.0,
        doc="the reach's approach turned about the vertical through the object, after 0, 1, 2 "
        "reaches halted short of it (then again from the first) [deg]; [0, 0, 0] = never",
    )
    camera_standoff: float = param(0.30, lo=0.15, hi=1.0, doc="EE-object while preparing [m]")
    surface_to_axis: float | None = param(
        None,
        lo=0.0,
        hi=0.2,
        doc="detected point to object axis, horizontally [m]; none = from the apparent width",
    )
    radius_bounds: tuple[float, float] = param(
        (0.015, 0.06), lo=0.0, hi=0.2, doc="object radius measured from the image, clipped [m]"
    )
    grasp_below_centre: float = param(0.02, lo=-0.1, hi=0.1, doc="grasp below the estimate [m]")
    grasp_fuse_frames: int = param(
        3, lo=1, hi=30, doc="still-camera detections averaged into the grasp pose"
    )
    still_base_speed: float = param(0.03, lo=0.001, hi=1.0, doc="camera still: base below [m/s]")
    still_base_rate: float = param(0.05, lo=0.001, hi=2.0, doc="... base below [rad/s]")
    still_arm_rate: float = param(0.08, lo=0.001, hi=2.0, doc="... Shelbow joints below [rad/s]")
    still_wrist_rate: float = param(0.2, lo=0.001, hi=5.0, doc="... wrist joints below [rad/s]")
    reach_tol: float = param(0.025, lo=0.002, hi=0.2, doc="reach position tolerance [m]")
    reach_settle_speed: float = param(
        0.02, lo=0.001, hi=1.0, doc="the reach ends with the end-effector below this speed [m/s]"
    )
    payload_kg: float = param(0.52, lo=0.0, hi=4.0, doc="expected object mass to carry [kg]")
    lift: float | None = param(
        None, lo=0.0, hi=0.5, doc="lift the object by this much [m]; none = from the grasp height"
    )
    lift_bounds: tuple[float, float] = param(
        (0.25, 0.35), lo=0.0, hi=0.5, doc="lift of a grasp 0.6 m below, and at, the shoulder [m]"
    )
    close_time_s: float = param(1.0, lo=0.1, hi=5.0, doc="gripper closing time [s]")
    held_min_opening: float = param(0.008, lo=0.0, hi=0.04, doc="pads blocked above this [m]")
    held_max_opening: float = param(0.040, lo=0.0, hi=0.0425, doc="and below this [m]")
    held_min_force: float = param(15.0, lo=0.0, hi=40.0, doc="|finger force| squeezing [N]")
    held_max_depth: float = param(0.12, lo=0.02, hi=0.5, doc="depth of the object in hand [m]")
    held_frame_age_s: float = param(0.2, lo=0.03, hi=2.0, doc="newest frame at most this old")
    backoff: float = param(0.15, lo=0.0, hi=0.4, doc="wrist back-off after a miss [m]")
    obstacles: ObstacleParams = param(ObstacleParams())
