"""Configuration of the planner: machines, rules and tasks, search, the state generator."""

from __future__ import annotations

from dataclasses import dataclass, field

from shared.config import require

SEARCH_NAMES = ("astar", "bfs")


@dataclass(frozen=True)
class ExecutionConfig:
    """How ``actions/execute`` carries actions out on the robot and watches them."""

    # Tries of an action's own motor commands again, while its pre-conditions still hold,
    # before the inverse function looks for another way (at once when they do not).
    retries: int = 1
    # Re-plans (a new sequence from the current percept) allowed in one execution.
    replans: int = 4
    # How fast Search turns the base, radians per second (positive: left).
    turn_radps: float = 0.35
    # How fast Approach drives, metres per second, and how it turns towards the object.
    approach_mps: float = 0.12
    centre_gain: float = 1.2
    # Approach drives only while the object is within this of straight ahead, radians.
    drive_within_rad: float = 0.35
    # How far Carry pulls a door, radians (at least the door-open threshold of the rules).
    carry_angle_rad: float = 1.35
    # Waypoints of a carried path.
    carry_points: int = 12
    # Reach corrects its aim this many times by the seen object against the hand (FK).
    reach_corrections: int = 3
    # ... until the hand is within this of the object, metres.
    reach_within_m: float = 0.01
    # Grab first puts the hand on the seen object when it is at most this far off, metres;
    # farther, the hand is not at it and Grab fails (the percepts' "at hand" is 7 cm).
    grab_aim_within_m: float = 0.08
    # While carrying, the base backs away when the hand's next point comes nearer the arm's base
    # than the first distance, until it is the second away, metres (the arm cannot fold more).
    carry_near_m: float = 0.36
    carry_far_m: float = 0.42
    # How fast the base backs away while carrying, metres per second.
    carry_back_mps: float = 0.06
    # Which side of the handle the door's hinge is, seen from the robot: "right" or "left".
    hinge_side: str = "right"
    # How far the hinge assumed before a pull (across the robot's heading) may be off, and how
    # far a seen handle place may be, metres: they weigh the hinge refitted on the way.
    hinge_prior_sd_m: float = 0.05
    handle_seen_sd_m: float = 0.01
    # A handle seen farther than this from the hand is not in it: its place is not on the arc.
    handle_place_within_m: float = 0.08
    # How long the gripper may take to open before a drive or a second grasp, seconds.
    gripper_secs: float = 6.0
    # While carrying, a held object seen not held counts as slipped only when seen within this
    # of the hand, metres: the hand cannot get further from it between two waypoints, so a
    # percept further away is a misperception (a handle cut by the image's edge), not a slip.
    slip_seen_within_m: float = 0.3
    # The arm is where it was sent when every joint is within this, radians.
    arm_tolerance_rad: float = 0.05
    # The arm's home pose (Leave, Release, Withdraw), radians.
    # (Folded up and back: the tool 0.26 m ahead of the arm's base and 0.25 m above it.)
    home_joints_rad: tuple[float, float, float, float, float] = (0.0, 1.4, -1.55, 0.0, 1.5)
    # Base commands are sent again this often while an action drives (the robot's watchdog).
    command_period_secs: float = 0.2
    # A percept is used only when newer than the last command and at most this old, seconds.
    stale_secs: float = 1.0

    def __post_init__(self) -> None:
        require(self.retries >= 0 and self.replans >= 0, "retries and replans must be >= 0")
        require(self.carry_points >= 2, "carry_points must be >= 2")
        require(self.hinge_side in ("right", "left"), "hinge_side must be right or left")
        require(self.hinge_prior_sd_m > 0, "hinge_prior_sd_m must be > 0")
        require(self.handle_seen_sd_m > 0, "handle_seen_sd_m must be > 0")
        require(self.handle_place_within_m > 0, "handle_place_within_m must be > 0")
        require(self.grab_aim_within_m > 0, "grab_aim_within_m must be > 0")
        require(self.command_period_secs > 0 and self.stale_secs > 0, "periods must be > 0")
        require(len(self.home_joints_rad) == 5, "home_joints_rad needs 5 values")


@dataclass(frozen=True)
class PlannerConfig:
    """Where the action library is, how plans are searched, how states are generated."""

    # Folder of the machine files (one per object type, and agent.toml); empty: the built-in.
    machines_dir: str = ""
    # The state generator's rules; empty: the built-in rules.toml.
    rules_path: str = ""
    # The named tasks; empty: the built-in tasks.toml.
    tasks_path: str = ""
    # SQLite file of the learnt complex actions; empty: in memory (``--data-dir`` sets it).
    db_path: str = ""
    # The inverse function's search: "astar" (factored heuristic) or "bfs"; both optimal.
    search: str = "astar"
    # States one search may generate before it gives up (bounds a query's memory, ~1 kB each).
    max_states: int = 200_000
    # Seconds one search may take before it gives up (bounds a query's answer time).
    max_search_secs: float = 5.0
    # Object instances one request may name (each multiplies the states to search).
    max_objects: int = 16
    # Snapshots kept in the percept history (the rules look back over them).
    history: int = 64
    # Snapshots are published at most this often, hertz (at the percepts' rate when slower).
    state_rate_hz: float = 20.0
    # A watched value is taken once it held for this many snapshots in a row (learning from
    # what was watched; steadies a value that flickers for a frame).
    hold_snapshots: int = 3
    # Demonstrator snapshots kept for learning from what was watched (20 Hz: ~16 minutes).
    watched_size: int = 20_000
    # A percept older than this is not used for a snapshot, seconds.
    stale_secs: float = 1.0
    # The robot counts an object reachable within this share of its arm's reach (schema/info):
    # at the very edge of the workspace the arm has no room to move.
    robot_reach_share: float = 0.85
    # The demonstrator's arm length (shoulder to wrist), metres: the scale of the
    # environment-demonstrator reading, whose percepts are in pixels.
    demonstrator_arm_m: float = 0.6
    # Where the robot's camera is in the arm base frame (x forward, y left, z up), metres,
    # for object positions given in the camera frame (x right, y down, z forward).
    camera_in_arm_m: tuple[float, float, float] = (0.1, 0.0, -0.05)
    # Where the arm base is on the robot (x forward, y left, z up), metres; schema/info's
    # mount replaces it once known.
    arm_in_robot_m: tuple[float, float, float] = (0.105, 0.0, 0.3185)
    # Carrying actions out on the robot.
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)
    # Object instances and their types, as vision names them.
    objects: tuple[tuple[str, str], ...] = (
        ("fridge_handle", "fridge_handle"),
        ("cylinder", "cylinder"),
    )

    def __post_init__(self) -> None:
        require(self.search in SEARCH_NAMES, f"search must be one of {SEARCH_NAMES}")
        require(self.max_states >= 100, "max_states must be >= 100")
        require(self.max_search_secs > 0, "max_search_secs must be > 0")
        require(self.max_objects >= 1, "max_objects must be >= 1")
        require(self.history >= 4, "history must be >= 4")
        require(self.hold_snapshots >= 1, "hold_snapshots must be >= 1")
        require(self.watched_size >= 10, "watched_size must be >= 10")
        require(self.state_rate_hz > 0, "state_rate_hz must be > 0")
        require(self.stale_secs > 0, "stale_secs must be > 0")
        require(self.demonstrator_arm_m > 0, "demonstrator_arm_m must be > 0")
        require(0 < self.robot_reach_share <= 1, "robot_reach_share must be in (0, 1]")
