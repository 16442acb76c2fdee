"""The follower's entity paths: one tree under `follow/`, plus its events under `events`."""

ROOT = "follow"
CAMERA_IDS = ("left", "right")
TOPDOWN = f"{ROOT}/topdown"
TD_GRID = f"{TOPDOWN}/grid"
TD_ROBOT = f"{TOPDOWN}/robot"
TD_CAMERAS = f"{TOPDOWN}/cameras"
TD_LASER = f"{TOPDOWN}/laser"
TD_SECTORS = f"{TOPDOWN}/sectors"
TD_COMMAND = f"{TOPDOWN}/command"
TD_TARGET = f"{TOPDOWN}/target"
TD_TRUTH = f"{TOPDOWN}/truth"
PLOTS = f"{ROOT}/plots"
PAN = f"{PLOTS}/pan"
TILT = f"{PLOTS}/tilt"
STEERING = f"{PLOTS}/steering"
SPEED = f"{PLOTS}/speed"
SECTORS = f"{PLOTS}/sectors"
DISTANCE = f"{PLOTS}/distance"
CLEARANCE = f"{PLOTS}/clearance"
SCENE = f"{ROOT}/3d"  # the 3-D view's own entities (robot frame, m, z up)
SCENE_ROBOT = f"{SCENE}/robot"
SCAN_PLANE = f"{SCENE}/scan"  # the laser's plane (a static translation to its height)
SCENE_LASER = f"{SCAN_PLANE}/points"
SCENE_SECTORS = f"{SCAN_PLANE}/sectors"
SCENE_TARGET = f"{SCENE}/target"
SCENE_TRUTH = f"{SCENE}/truth"
EVENTS = "events/follow"  # this pipeline's events (the run's own: blueprints.archetypes)


def camera_root(camera_id: str) -> str:
    return f"{ROOT}/{camera_id}"


def image_entity(camera_id: str) -> str:
    return f"{ROOT}/{camera_id}/image"


def region_entity(camera_id: str) -> str:
    return f"{ROOT}/{camera_id}/region"


def grid_entity(camera_id: str) -> str:
    return f"{ROOT}/{camera_id}/grid"


def centroid_entity(camera_id: str) -> str:
    return f"{ROOT}/{camera_id}/grid/centroid"
