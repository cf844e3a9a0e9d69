"""Reads a lobe bench scene (TOML plus `-D` overrides) into plain Python data that the peer
renderers' scripts translate into their own scenes. Only what the bench scenes use is read;
anything else is an error, so a scene and its translation cannot drift apart silently."""

import math
import os
import tomllib


def apply_override(table, define):
    key, value = define.split("=", 1)
    *parents, last = key.split(".")
    for k in parents:
        table = table.setdefault(k, {})
    table[last] = tomllib.loads(f"v = {value}")["v"]


def rgb(v):
    return [float(v)] * 3 if isinstance(v, (int, float)) else [float(x) for x in v]


def load(path, overrides):
    with open(path, "rb") as f:
        s = tomllib.load(f)
    for d in overrides:
        apply_override(s, d)
    render = s.get("render", {})
    scene = {
        "camera": s["camera"],
        "width": s["film"]["width"],
        "height": s["film"]["height"],
        "spp": render.get("spp", 64),
        "max_bounces": render.get("max_bounces", 8),
        "rr_depth": render.get("rr_depth", 3),
        "environment": rgb(s["environment"]["radiance"]) if "environment" in s else None,
        "materials": {},
        "shapes": [],
        "lights": [],
    }
    for name, m in s.get("materials", {}).items():
        if m["type"] == "lambert":
            scene["materials"][name] = {"type": "lambert", "rd": rgb(m["rd"])}
        elif m["type"] == "ashikhmin-shirley":
            scene["materials"][name] = {"type": "ashikhmin-shirley", "rs": rgb(m["rs"]), "rd": rgb(m.get("rd", 0)),
                                        "nu": float(m["nu"]), "nv": float(m["nv"])}
        else:
            raise ValueError(f"{path}: materials.{name}: unknown type {m['type']}")
    base = os.path.dirname(path)
    for i, sh in enumerate(s.get("shapes", [])):
        if "tangent_rotation" in sh:
            raise ValueError(f"{path}: shapes[{i}]: tangent_rotation has no translation here")
        # lobe's default tangent rules (README's scene format), unless the shape names its own
        default = {"quad": lambda: ("along", normalize(sh["edge1"])),
                   "sphere": lambda: ("around", [0.0, 1.0, 0.0]),
                   "cylinder": lambda: ("around", normalize(sh["axis"])),
                   "mesh": lambda: ("around", [0.0, 1.0, 0.0])}  # for meshes without texture coordinates
        if sh["type"] not in default:
            raise ValueError(f"{path}: shapes[{i}]: type {sh['type']} has no translation here")
        tangent = sh.get("tangent")
        if tangent is None:
            tangent = default[sh["type"]]()
        elif isinstance(tangent, dict) and len(tangent) == 1 and next(iter(tangent)) in ("around", "along"):
            rule, axis = next(iter(tangent.items()))
            tangent = (rule, normalize(axis))
        else:
            raise ValueError(f"{path}: shapes[{i}].tangent = {tangent!r} has no translation here")
        if sh["type"] == "quad":
            scene["shapes"].append({"type": "quad", "corner": sh["corner"], "edge1": sh["edge1"], "edge2": sh["edge2"],
                                    "material": sh["material"], "tangent": tangent})
        elif sh["type"] == "sphere":
            scene["shapes"].append({"type": "sphere", "center": sh["center"], "radius": sh["radius"],
                                    "material": sh["material"], "tangent": tangent})
        elif sh["type"] == "cylinder":
            scene["shapes"].append({"type": "cylinder", "base": sh["base"], "axis": sh["axis"], "radius": sh["radius"],
                                    "material": sh["material"], "tangent": tangent})
        elif sh["type"] == "mesh":
            file = os.path.join(base, sh["file"])
            with open(file) as f:
                lines = f.read().splitlines()
            has_normals = any(line.startswith("vn ") for line in lines)
            if "tangent" not in sh and any(line.startswith("vt ") for line in lines):
                raise ValueError(f"{path}: shapes[{i}]: tangents from texture coordinates have no translation here")
            scene["shapes"].append({
                "type": "mesh", "file": os.path.abspath(file), "normals": has_normals,
                "translate": sh.get("translate", [0, 0, 0]), "scale": sh.get("scale", 1.0),
                "rotate_y": sh.get("rotate_y", 0.0), "material": sh["material"], "tangent": tangent,
            })
    if "map" in s.get("environment", {}):
        raise ValueError(f"{path}: environment.map has no translation here")
    for i, l in enumerate(s.get("lights", [])):
        if l.get("type", "quad") != "quad":
            raise ValueError(f"{path}: lights[{i}]: type {l['type']} has no translation here")
        scene["lights"].append({"corner": l["corner"], "edge1": l["edge1"], "edge2": l["edge2"], "radiance": rgb(l["radiance"])})
    return scene


def beckmann_alpha(n):
    """The Beckmann roughness whose lobe matches a Phong exponent n (Walter et al. 2007)."""
    return math.sqrt(2.0 / (n + 2.0))


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def normalize(a):
    n = math.sqrt(sum(x * x for x in a))
    return [x / n for x in a]


def quad_frame(q):
    """The 4×4 row-major matrix taking the square [-1, 1]² (normal +z) onto a quad."""
    e1, e2 = q["edge1"], q["edge2"]
    n = normalize(cross(e1, e2))
    c = [q["corner"][k] + 0.5 * (e1[k] + e2[k]) for k in range(3)]
    return [[0.5 * e1[r], 0.5 * e2[r], n[r], c[r]] for r in range(3)] + [[0, 0, 0, 1]]
