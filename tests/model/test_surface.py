"""The contact surface: capsule samples lie on the capsule with unit outward normals, about a spacing apart; the
URDF's collision meshes load as points on the links that carry them."""

import numpy as np
import pytest

import nsmo
from nsmo.errors import ConfigError, UrdfError
from nsmo.model.surface import ContactSurface, capsule_points, link_segment


def test_capsule_points_lie_on_the_capsule():
    a, b, r = np.array([0.1, 0.0, 0.0]), np.array([0.1, 0.0, 0.4]), 0.05
    p, n = capsule_points(a, b, r, 0.01)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    ab = b - a
    s = np.clip((p - a) @ ab / (ab @ ab), 0, 1)
    near = a + s[:, None] * ab
    np.testing.assert_allclose(np.linalg.norm(p - near, axis=1), r, atol=1e-12)      # on the surface
    np.testing.assert_allclose(p - near, r * n, atol=1e-12)                          # the normal points out
    # about one point per spacing²: the capsule's area 2π r L + 4π r² over 1 cm²
    area = 2 * np.pi * r * 0.4 + 4 * np.pi * r**2
    assert 0.8 * area / 1e-4 < len(p) < 1.6 * area / 1e-4


def test_capsules_follow_the_links():
    ur5 = nsmo.load_robot("ur5")
    s = ContactSurface.capsules(ur5, 0.06)
    assert set(np.unique(s.joint)) == set(range(6)) and s.link_names == ur5.link_names
    a, b = link_segment(ur5, "forearm_link")
    on = s.on(2)                         # the forearm's points: within its capsule's reach of its axis
    ab = b - a
    t = np.clip((s.points[on] - a) @ ab / (ab @ ab), 0, 1)
    np.testing.assert_allclose(np.linalg.norm(s.points[on] - (a + t[:, None] * ab), axis=1), 0.06, atol=1e-9)
    with pytest.raises(ConfigError, match="radius"):
        ContactSurface.capsules(ur5, [0.05, 0.05])
    with pytest.raises(ConfigError, match="spacing"):
        ContactSurface.capsules(ur5, 0.05, spacing=0.0)


def test_collision_meshes():
    ur5 = nsmo.load_robot("ur5")
    s = ContactSurface.collision(ur5, spacing=0.02)
    assert set(np.unique(s.joint)) == set(range(6))
    np.testing.assert_allclose(np.linalg.norm(s.normals, axis=1), 1.0, atol=1e-9)
    for j in range(6):                   # the triangles' normals point away from the link's inside, mostly
        on = s.on(j)
        outward = np.sum((s.points[on] - s.points[on].mean(axis=0)) * s.normals[on], axis=1) > 0
        assert outward.mean() > 0.7, j
    with pytest.raises(UrdfError, match="no <collision>"):
        ContactSurface.collision(nsmo.load_robot("paper_2dof"))
