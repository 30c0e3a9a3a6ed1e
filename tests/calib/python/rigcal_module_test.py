"""The rigcal Python module against an independent pinhole projection written here in numpy.

A two-camera, distortion-free calibration.yaml is written by hand; points projected with
K [R | t] X triangulate back to themselves, the module's projection matches numpy's, covariances
are symmetric and shrink without the calibration term, and bad input raises with a message.
"""

import os
import tempfile
import unittest

import numpy as np

import rigcal

K = np.array([[1000.0, 0.0, 640.0], [0.0, 1000.0, 480.0], [0.0, 0.0, 1.0]])
# cam2: 200 mm along the master's x, turned 10 degrees about y towards the points.
ANGLE = np.radians(-10.0)
R2 = np.array([[np.cos(ANGLE), 0.0, np.sin(ANGLE)], [0.0, 1.0, 0.0], [-np.sin(ANGLE), 0.0, np.cos(ANGLE)]])
C2 = np.array([200.0, 0.0, 0.0])
T2 = -R2 @ C2


def rows(m):
    return "[" + ", ".join("[" + ", ".join(repr(float(v)) for v in r) + "]" for r in m) + "]"


def calibration_yaml(with_covariance):
    cameras = ""
    for name, R, t in (("cam1", np.eye(3), np.zeros(3)), ("cam2", R2, T2)):
        cameras += f"""  - name: {name}
    side: front
    image_size: [1280, 960]
    K: {rows(K)}
    dist: [0, 0, 0, 0, 0]
    R: {rows(R)}
    t_mm: [{t[0]!r}, {t[1]!r}, {t[2]!r}]
"""
    text = f"""master: cam1
glass:
  thickness_mm: {{value: 0, sigma: 0, estimated: false}}
  refractive_index: {{value: 1.5, sigma: 0, estimated: false}}
cameras:
{cameras}residuals: {{rms_px: 0.1414213562373095, count: 100}}
"""
    if with_covariance:
        text += """covariance:
  noise_px: 0.1
  includes_intrinsics: true
  parameters: [cam2.tx, cam2.ty, cam2.tz, cam1.fx, cam2.fx]
  matrix:
    - [0.0004, 0, 0, 0, 0]
    - [0, 0.0004, 0, 0, 0]
    - [0, 0, 0.0009, 0, 0]
    - [0, 0, 0, 0.25, 0]
    - [0, 0, 0, 0, 0.25]
"""
    return text


def pinhole(R, t, X):
    x = (R @ X.T).T + t
    uv = (K @ (x / x[:, 2:3]).T).T
    return uv[:, :2]


class RigcalModule(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.path = os.path.join(self.dir.name, "calibration.yaml")
        with open(self.path, "w") as f:
            f.write(calibration_yaml(True))
        self.cal = rigcal.Calibration.load(self.path)
        rng = np.random.default_rng(1)
        self.X = np.column_stack([rng.uniform(-100, 200, 20), rng.uniform(-80, 80, 20), rng.uniform(600, 900, 20)])

    def tearDown(self):
        self.dir.cleanup()

    def test_cameras_and_noise(self):
        self.assertEqual(self.cal.cameras, ["cam1", "cam2"])
        self.assertEqual(self.cal.master, "cam1")
        self.assertAlmostEqual(self.cal.pixel_sigma, 0.1)
        self.assertTrue(self.cal.has_covariance)

    def test_projection_matches_a_pinhole(self):
        np.testing.assert_allclose(self.cal.project("cam1", self.X), pinhole(np.eye(3), np.zeros(3), self.X), atol=1e-9)
        np.testing.assert_allclose(self.cal.project(1, self.X), pinhole(R2, T2, self.X), atol=1e-9)
        behind = self.cal.project("cam1", np.array([[0.0, 0.0, -100.0]]))
        self.assertTrue(np.isnan(behind).all())

    def test_triangulation_recovers_the_points_with_their_covariance(self):
        obs = {"cam1": pinhole(np.eye(3), np.zeros(3), self.X), "cam2": pinhole(R2, T2, self.X)}
        points, covariances = self.cal.triangulate(obs)
        self.assertEqual(points.shape, (20, 3))
        self.assertEqual(covariances.shape, (20, 3, 3))
        np.testing.assert_allclose(points, self.X, atol=1e-7)
        np.testing.assert_allclose(covariances, np.transpose(covariances, (0, 2, 1)), rtol=1e-9, atol=1e-15)
        self.assertTrue((np.linalg.eigvalsh(covariances) > 0).all())
        _, pixel_only = self.cal.triangulate(obs, calibration_uncertainty=False)
        self.assertTrue((np.trace(pixel_only, axis1=1, axis2=2) < np.trace(covariances, axis1=1, axis2=2)).all())
        _, double_noise = self.cal.triangulate(obs, pixel_sigma=0.2, calibration_uncertainty=False)
        np.testing.assert_allclose(double_noise, 4 * pixel_only, rtol=1e-9)
        # Depth along the baseline's normal is the worst-determined direction of a stereo pair.
        self.assertTrue((pixel_only[:, 2, 2] > pixel_only[:, 0, 0]).all())

    def test_a_point_seen_once_is_named(self):
        uv2 = pinhole(R2, T2, self.X)
        uv2[3] = np.nan
        with self.assertRaisesRegex(ValueError, "point 3: a point needs two cameras"):
            self.cal.triangulate({"cam1": pinhole(np.eye(3), np.zeros(3), self.X), "cam2": uv2})
        with self.assertRaises(KeyError):
            self.cal.project("cam9", self.X)
        with self.assertRaisesRegex(ValueError, "N x 3"):
            self.cal.project("cam1", np.zeros((4, 2)))

    def test_a_bad_file_names_its_line(self):
        bad = os.path.join(self.dir.name, "bad.yaml")
        with open(bad, "w") as f:
            f.write(calibration_yaml(True).replace("cam2.fx]", "cam7.fx]"))
        with self.assertRaisesRegex(ValueError, r"bad\.yaml:\d+: covariance\.parameters\[4\]"):
            rigcal.Calibration.load(bad)

    def test_an_older_file_loads_without_the_calibration_term(self):
        old = os.path.join(self.dir.name, "old.yaml")
        with open(old, "w") as f:
            f.write(calibration_yaml(False))
        cal = rigcal.Calibration.load(old)
        self.assertFalse(cal.has_covariance)
        obs = {"cam1": pinhole(np.eye(3), np.zeros(3), self.X), "cam2": pinhole(R2, T2, self.X)}
        _, with_term = cal.triangulate(obs)
        _, without = cal.triangulate(obs, calibration_uncertainty=False)
        np.testing.assert_allclose(with_term, without)


if __name__ == "__main__":
    unittest.main()
