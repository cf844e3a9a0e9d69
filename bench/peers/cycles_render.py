"""Renders a lobe bench scene with Blender's Cycles (the `bpy` wheel, CPU) and prints JSON.

    python cycles_render.py SCENE.toml OUT.exr RUNS [-D key=value ...]

Same camera, film, spp and path length (Cycles counts bounces after the camera hit, as lobe
counts surface interactions), a 1-pixel box filter, no adaptive sampling, no denoising, no
light tree (lobe picks lights by power), two threads. Cycles cannot turn Russian roulette
off. Its time is the median over RUNS of the whole `render()` call, which includes Cycles'
scene sync and BVH build: bpy reports no render-only time."""

import json
import math
import os
import statistics
import sys
import time

import bpy
from mathutils import Matrix, Vector

import scene as bench_scene


def material(name, m):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    if m["type"] == "lambert":
        b = nodes.new("ShaderNodeBsdfDiffuse")
        b.inputs["Color"].default_value = (*m["rd"], 1.0)
        b.inputs["Roughness"].default_value = 0.0
    else:  # anisotropic Beckmann metal of the matching widths
        if any(x != 0 for x in m["rd"]):
            raise ValueError(f"materials.{name}: only Ashikhmin–Shirley metals (rd = 0) have a Cycles equivalent")
        b = nodes.new("ShaderNodeBsdfAnisotropic")
        b.distribution = "BECKMANN"
        au, av = bench_scene.beckmann_alpha(m["nu"]), bench_scene.beckmann_alpha(m["nv"])
        # Cycles: alpha = roughness², alpha_u = alpha / (1 - a), alpha_v = alpha (1 - a) for a ≥ 0.
        alpha = math.sqrt(au * av)
        b.inputs["Color"].default_value = (*m["rs"], 1.0)
        b.inputs["Roughness"].default_value = math.sqrt(alpha)
        b.inputs["Anisotropy"].default_value = 1.0 - alpha / max(au, av)
    links.new(b.outputs[0], out.inputs["Surface"])
    return mat


def emission(rgb):
    mat = bpy.data.materials.new("light")
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out, e = nodes.new("ShaderNodeOutputMaterial"), nodes.new("ShaderNodeEmission")
    e.inputs["Color"].default_value = (*rgb, 1.0)
    e.inputs["Strength"].default_value = 1.0
    links.new(e.outputs[0], out.inputs["Surface"])
    return mat


def quad_object(name, q, mat):
    c, e1, e2 = q["corner"], q["edge1"], q["edge2"]
    verts = [c, [c[k] + e1[k] for k in range(3)], [c[k] + e1[k] + e2[k] for k in range(3)], [c[k] + e2[k] for k in range(3)]]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], [[0, 1, 2, 3]])
    obj = bpy.data.objects.new(name, mesh)
    obj.data.materials.append(mat)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def build(s):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scn = bpy.context.scene
    scn.render.engine = "CYCLES"
    cy = scn.cycles
    cy.device = "CPU"
    cy.samples = s["spp"]
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.use_light_tree = False
    cy.max_bounces = cy.diffuse_bounces = cy.glossy_bounces = s["max_bounces"]
    cy.transmission_bounces = cy.volume_bounces = cy.transparent_max_bounces = 0
    cy.caustics_reflective = cy.caustics_refractive = True
    cy.sample_clamp_direct = cy.sample_clamp_indirect = 0.0
    cy.pixel_filter_type = "BOX"
    cy.filter_width = 1.0
    scn.render.threads_mode = "FIXED"
    scn.render.threads = int(os.environ.get("THREADS", os.cpu_count()))
    scn.render.resolution_x, scn.render.resolution_y = s["width"], s["height"]
    scn.render.resolution_percentage = 100
    scn.view_settings.view_transform = "Standard"
    scn.render.image_settings.file_format = "OPEN_EXR"
    scn.render.image_settings.color_depth = "32"
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (*(s["environment"] or [0, 0, 0]), 1.0)
    bg.inputs["Strength"].default_value = 1.0
    scn.world = world
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    c = s["camera"]
    cam.data.sensor_fit = "VERTICAL"
    cam.data.angle_y = math.radians(c["fov_y"])
    cam.location = Vector(c["position"])
    forward = (Vector(c["look_at"]) - Vector(c["position"])).normalized()
    right = forward.cross(Vector(c.get("up", [0, 1, 0]))).normalized()
    up = right.cross(forward)
    # A Blender camera looks down its -z with +y up; lobe's world is y-up and stays so here.
    cam.matrix_world = Matrix((
        (right.x, up.x, -forward.x, c["position"][0]),
        (right.y, up.y, -forward.y, c["position"][1]),
        (right.z, up.z, -forward.z, c["position"][2]),
        (0, 0, 0, 1),
    ))
    scn.collection.objects.link(cam)
    scn.camera = cam
    mats = {name: material(name, m) for name, m in s["materials"].items()}
    for i, sh in enumerate(s["shapes"]):
        if sh["type"] == "quad":
            quad_object(f"shape{i}", sh, mats[sh["material"]])
        elif sh["type"] != "mesh":
            raise ValueError(f"shapes[{i}]: type {sh['type']} has no Cycles translation here")
        else:
            bpy.ops.wm.obj_import(filepath=sh["file"], forward_axis="Y", up_axis="Z")  # as written: no axis change
            obj = bpy.context.selected_objects[0]
            obj.matrix_world = (Matrix.Translation(sh["translate"]) @ Matrix.Rotation(math.radians(sh["rotate_y"]), 4, "Y")
                                @ Matrix.Scale(sh["scale"], 4))
            obj.data.materials.clear()
            obj.data.materials.append(mats[sh["material"]])
            if not sh["normals"]:
                for p in obj.data.polygons:
                    p.use_smooth = False
    for i, l in enumerate(s["lights"]):
        quad_object(f"light{i}", l, emission(l["radiance"]))


def main():
    path, out, runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
    defines = [a for a in sys.argv[4:] if a != "-D"]
    build(bench_scene.load(path, defines))
    bpy.context.scene.render.filepath = os.path.abspath(out)
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        times.append(time.perf_counter() - t)
    print(json.dumps({"variant": "cycles", "seconds": statistics.median(times), "runs": times}))


main()
