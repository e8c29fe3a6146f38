"""ROS 2 message definitions, as a bag stores them: the ``ros2msg`` schema encoding.

rosbag2 (docs/message_definition_encoding.md) stores a type's *complete* definition: its own
``.msg`` text first, then every type it uses, recursively, each once, after a two-line delimiter
(80 ``=`` and ``MSG: pkg/msg/Type``). The field lists below are those of ROS 2 Humble and Jazzy
(``common_interfaces``; comments left out, constants kept). Field types are written as in the
``.msg`` files: ``pkg/Type``, or a bare ``Type`` for one of the same package.

Only qnav's topics need these: ``nav_msgs/msg/OccupancyGrid``, ``nav_msgs/msg/Path``,
``geometry_msgs/msg/PoseStamped`` and ``visualization_msgs/msg/MarkerArray``.
"""

from __future__ import annotations

__all__ = ["DELIMITER", "MARKER", "MESSAGE_ENCODING", "SCHEMA_ENCODING", "dependencies", "msgdef"]

#: The line between two definitions of a complete definition.
DELIMITER = "=" * 80
#: The MCAP schema and message encodings of ROS 2 messages.
SCHEMA_ENCODING, MESSAGE_ENCODING = "ros2msg", "cdr"

#: visualization_msgs/Marker constants qnav uses.
MARKER = {"CUBE_LIST": 6, "ADD": 0, "DELETEALL": 3}

_MARKER_CONSTANTS = """int32 ARROW=0
int32 CUBE=1
int32 SPHERE=2
int32 CYLINDER=3
int32 LINE_STRIP=4
int32 LINE_LIST=5
int32 CUBE_LIST=6
int32 SPHERE_LIST=7
int32 POINTS=8
int32 TEXT_VIEW_FACING=9
int32 MESH_RESOURCE=10
int32 TRIANGLE_LIST=11
int32 ADD=0
int32 MODIFY=0
int32 DELETE=2
int32 DELETEALL=3
"""

#: Each type's own ``.msg`` text, by its full name.
_TEXT: dict[str, str] = {
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/msg/Duration": "int32 sec\nuint32 nanosec\n",
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/msg/ColorRGBA": "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    "geometry_msgs/msg/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/msg/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/msg/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/msg/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/msg/PoseStamped": "std_msgs/Header header\nPose pose\n",
    "nav_msgs/msg/MapMetaData": (
        "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\n"
        "geometry_msgs/Pose origin\n"
    ),
    "nav_msgs/msg/OccupancyGrid": "std_msgs/Header header\nMapMetaData info\nint8[] data\n",
    "nav_msgs/msg/Path": "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
    "sensor_msgs/msg/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data\n",
    "visualization_msgs/msg/UVCoordinate": "float32 u\nfloat32 v\n",
    "visualization_msgs/msg/MeshFile": "string filename\nuint8[] data\n",
    "visualization_msgs/msg/Marker": _MARKER_CONSTANTS
    + (
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
        "builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n"
        "std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n"
        "UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nMeshFile mesh_file\n"
        "bool mesh_use_embedded_materials\n"
    ),
    "visualization_msgs/msg/MarkerArray": "Marker[] markers\n",
}

_PRIMITIVES = frozenset(
    [
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
        "wstring",
    ]
)


def _field_types(name: str) -> list[str]:
    """The full names of the message types ``name``'s fields use, in field order."""
    package = name.split("/", 1)[0]
    out = []
    for line in _TEXT[name].splitlines():
        words = line.split()
        if len(words) < 2 or "=" in line:  # a constant
            continue
        base = words[0].split("[", 1)[0]
        if base in _PRIMITIVES:
            continue
        pkg, _, typ = base.rpartition("/")
        out.append(f"{pkg or package}/msg/{typ}")
    return out


def dependencies(name: str) -> list[str]:
    """Every type ``name`` uses, recursively, each once, depth first in field order."""
    seen: list[str] = []

    def visit(n: str) -> None:
        for dep in _field_types(n):
            if dep not in seen:
                seen.append(dep)
                visit(dep)

    visit(name)
    return seen


def msgdef(name: str) -> str:
    """The complete ``ros2msg`` definition of ``name`` (e.g. ``"nav_msgs/msg/OccupancyGrid"``),
    as rosbag2 writes it into a bag's schema record."""
    parts = [_TEXT[name]]
    for dep in dependencies(name):
        parts.append(f"{DELIMITER}\nMSG: {dep}\n{_TEXT[dep]}")
    return "".join(parts)
