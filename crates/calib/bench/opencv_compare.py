#!/usr/bin/env python3
"""Compare ferrobot-calib with OpenCV on the same synthetic data (a bench, not a test).

    ferrobot arm calibrate --seed 0 --dump /tmp/calib-dump --json
    python3 crates/calib/bench/opencv_compare.py /tmp/calib-dump

Reads the folder `--dump` writes (calibration_data.json and the PGM images) and runs
  1. cv2.calibrateCamera on *our* detected corners (the same input our Zhang + LM had),
  2. cv2.findChessboardCorners + cv2.cornerSubPix on the same images, then cv2.calibrateCamera
     on OpenCV's own corners (detector against detector),
  3. cv2.calibrateHandEye (Park–Martin and Tsai–Lenz) on the flange poses and the board poses
     OpenCV's calibrateCamera found in step 1,
and prints one JSON object: every error against the truth, ours beside OpenCV's.
Needs numpy and opencv-python-headless (pip install opencv-python-headless).
"""

import json
import math
import sys
from pathlib import Path

import cv2
import numpy as np


def rotation_angle_deg(r):
    c = (np.trace(r) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def pose(p):
    return np.array(p["rotation"], dtype=np.float64), np.array(p["translation_m"], dtype=np.float64)


def pose_error(estimate, truth):
    (r, t), (rt, tt) = estimate, truth
    return float(np.linalg.norm(t - tt) * 1e3), rotation_angle_deg(r.T @ rt)


def intrinsics_errors(k, dist, truth):
    d = dist.ravel()
    true_d = [truth["distortion"][n] for n in ("k1", "k2", "p1", "p2", "k3")]
    return {
        "fx_error_relative": float((k[0, 0] - truth["fx"]) / truth["fx"]),
        "fy_error_relative": float((k[1, 1] - truth["fy"]) / truth["fy"]),
        "cx_error_px": float(k[0, 2] - truth["cx"]),
        "cy_error_px": float(k[1, 2] - truth["cy"]),
        "distortion_error": [float(a - b) for a, b in zip(d[:5], true_d)],
    }


def ours_errors(ours, truth):
    k = np.array([[ours["fx"], 0, ours["cx"]], [0, ours["fy"], ours["cy"]], [0, 0, 1]])
    dist = np.array([ours["distortion"][n] for n in ("k1", "k2", "p1", "p2", "k3")])
    return intrinsics_errors(k, dist, truth)


def rms_to_truth(found, truth):
    d = np.asarray(found).reshape(-1, 2) - np.asarray(truth).reshape(-1, 2)
    return float(np.sqrt((d * d).sum(axis=1).mean()))


def main():
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/calib-dump")
    data = json.loads((folder / "calibration_data.json").read_text())
    width, height = data["image_size"]
    board = data["board"]
    object_points = np.array(data["object_points"], dtype=np.float32)
    truth = data["truth"]["intrinsics"]
    flags = 0  # k1, k2, p1, p2, k3 free: the model ferrobot fits
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-12)

    # 1. OpenCV's calibrateCamera on our corners.
    ours_corners = [np.array(v, dtype=np.float32).reshape(-1, 1, 2) for v in data["corners"]]
    rms, k, dist, rvecs, tvecs = cv2.calibrateCamera(
        [object_points] * len(ours_corners), ours_corners, (width, height), None, None, flags=flags, criteria=criteria
    )
    same_corners = {"rms_px": float(rms), **intrinsics_errors(k, dist, truth)}

    # 2. OpenCV's detector on the same images.
    found_all, cv_corners, truth_sets, missed = [], [], [], []
    for index, name in enumerate(data["images"]):
        image = cv2.imread(str(folder / name), cv2.IMREAD_GRAYSCALE)
        ok, corners = cv2.findChessboardCorners(image, (board["cols"], board["rows"]))
        if not ok:
            missed.append(index)
            continue
        corners = cv2.cornerSubPix(image, corners, (5, 5), (-1, -1), (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 40, 1e-4))
        true_view = np.array(data["true_corners"][index])
        # OpenCV's order may start at the opposite corner: compare in whichever order fits.
        flat = corners.reshape(-1, 2)
        if rms_to_truth(flat[::-1], true_view) < rms_to_truth(flat, true_view):
            flat = flat[::-1].copy()
        cv_corners.append(flat.reshape(-1, 1, 2).astype(np.float32))
        truth_sets.append(true_view)
        found_all.append(index)
    opencv_detector = {"views_found": len(found_all), "views_missed": missed}
    if len(cv_corners) >= 3:
        rms2, k2, dist2, _, _ = cv2.calibrateCamera(
            [object_points] * len(cv_corners), cv_corners, (width, height), None, None, flags=flags, criteria=criteria
        )
        opencv_detector.update(
            {
                "corner_rms_to_truth_px": rms_to_truth(np.concatenate([c.reshape(-1, 2) for c in cv_corners]), np.concatenate(truth_sets)),
                "rms_px": float(rms2),
                **intrinsics_errors(k2, dist2, truth),
            }
        )
    ours_detector_rms = rms_to_truth(np.concatenate([np.array(v) for v in data["corners"]]), np.concatenate([np.array(v) for v in data["true_corners"]]))

    # 3. Hand-eye on the flange poses and OpenCV's board poses from step 1.
    flanges = [pose(p) for p in data["base_from_flange"]]
    r_g2b = [r for r, _ in flanges]
    t_g2b = [t.reshape(3, 1) for _, t in flanges]
    r_t2c = [cv2.Rodrigues(r)[0] for r in rvecs]
    t_t2c = [t.reshape(3, 1) for t in tvecs]
    true_x = pose(data["truth"]["flange_from_camera"])
    hand_eye = {}
    for name, method in (("park_martin", cv2.CALIB_HAND_EYE_PARK), ("tsai_lenz", cv2.CALIB_HAND_EYE_TSAI)):
        r, t = cv2.calibrateHandEye(r_g2b, t_g2b, r_t2c, t_t2c, method=method)
        mm, deg = pose_error((r, t.ravel()), true_x)
        hand_eye[name] = {"translation_error_mm": mm, "rotation_error_deg": deg}
    # The same OpenCV solver on *our* board poses, to separate extrinsics from solver.
    ours_poses = [pose(p) for p in data["camera_from_board"]]
    r, t = cv2.calibrateHandEye(r_g2b, t_g2b, [p[0] for p in ours_poses], [p[1].reshape(3, 1) for p in ours_poses], method=cv2.CALIB_HAND_EYE_PARK)
    mm, deg = pose_error((r, t.ravel()), true_x)
    hand_eye["park_martin_on_our_extrinsics"] = {"translation_error_mm": mm, "rotation_error_deg": deg}

    ours = data["ours"]
    ours_x = pose(ours["flange_from_camera"])
    ours_pm = pose(ours["park_martin"])
    mm, deg = pose_error(ours_x, true_x)
    pm_mm, pm_deg = pose_error(ours_pm, true_x)
    result = {
        "opencv_version": cv2.__version__,
        "views": len(data["corners"]),
        "camera": {
            "ferrobot": {"rms_px": ours["rms_px"], "corner_rms_to_truth_px": ours_detector_rms, **ours_errors(ours["intrinsics"], truth)},
            "opencv_on_our_corners": same_corners,
            "opencv_detector_and_calibration": opencv_detector,
        },
        "hand_eye": {
            "ferrobot_refined": {"translation_error_mm": mm, "rotation_error_deg": deg},
            "ferrobot_park_martin": {"translation_error_mm": pm_mm, "rotation_error_deg": pm_deg},
            "opencv": hand_eye,
        },
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
