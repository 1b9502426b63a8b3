import numpy as np

from hacman_drake.perception.goal_flow import ground_truth_flow, mean_flow_distance
from hacman_drake.perception.observation import Observation
from hacman_drake.perception.point_cloud import PerceptionConfig, fixed_size_observation, voxel_downsample, SegmentedCloud

VOXEL = 0.005


def test_voxel_downsample_keeps_one_point_per_cell():
    rng = np.random.default_rng(0)
    # Cells are centred on multiples of the voxel: [-2.5 mm, 47.5 mm) spans exactly 10 per axis.
    pts = rng.uniform(-0.5 * VOXEL, 0.05 - 0.5 * VOXEL, size=(20000, 3))
    out, _ = voxel_downsample(pts, VOXEL)
    cells = np.floor(out / VOXEL + 0.5).astype(int)
    assert len(np.unique(cells, axis=0)) == len(out)  # centroids stay in their cell
    assert len(out) == 1000  # 10 x 10 x 10 cells, all hit by 20k points
    d = np.linalg.norm(out[:, None] - out[None], axis=-1) + np.eye(len(out))
    nearest = d.min(axis=1)
    assert abs(np.median(nearest) - VOXEL) < 0.3 * VOXEL


def test_cube_cloud_extents_normals_and_mask(task_sim):
    task_sim.reset(xyz=(0.02, -0.01, 0.03))
    cloud = task_sim.task.diagram.GetSubsystemByName("observer").GetOutputPort("segmented_cloud").Eval(
        task_sim.task.observer.GetMyContextFromRoot(task_sim.root)
    )
    P = cloud.object_points_m3
    lo, hi = np.array([-0.01, -0.04, 0.0]), np.array([0.05, 0.02, 0.06])
    assert len(P) > 200
    # Visible faces span the cube: extents within one voxel of the true box.
    np.testing.assert_allclose(P.min(axis=0)[:2], lo[:2], atol=VOXEL)
    np.testing.assert_allclose(P.max(axis=0), hi, atol=VOXEL)
    assert P.min(axis=0)[2] < 0.01
    # Normals point outward from the cube centre (edges blur a few).
    centre = np.array([0.02, -0.01, 0.03])
    outward = np.einsum("ij,ij->i", cloud.object_normals_m3, P - centre) > 0
    assert outward.mean() > 0.97
    np.testing.assert_allclose(np.linalg.norm(cloud.object_normals_m3, axis=1), 1.0, atol=1e-6)
    # Object voxel spacing at 5 mm: one point per 5 mm cell.
    cells = np.floor(P / VOXEL + 0.5).astype(int)
    assert len(np.unique(cells, axis=0)) == len(P)
    # Background excludes the cube: no background point inside the box.
    B = cloud.background_points_m3
    inside = np.all((B > lo + 1e-3) & (B < hi - 1e-3), axis=1)
    assert not inside.any() and len(B) > 100


def test_fixed_size_observation_pads_and_masks():
    cfg = PerceptionConfig(num_object_points=8, num_background_points=4)
    cloud = SegmentedCloud(np.ones((5, 3)), np.tile([0, 0, 1.0], (5, 1)), np.zeros((10, 3)))
    obs = fixed_size_observation(cloud, cfg, np.random.default_rng(0))
    assert obs.points_n3.shape == (12, 3)
    np.testing.assert_array_equal(obs.object_mask_n, [1] * 5 + [0] * 3 + [0] * 4)
    np.testing.assert_array_equal(obs.valid_n, [1] * 5 + [0] * 3 + [1] * 4)


def test_goal_flow_translation_and_rotation_by_hand():
    pts = np.array([[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [5.0, 5.0, 5.0]], np.float32)
    mask = np.array([1.0, 1.0, 0.0], np.float32)
    X_WO = np.eye(4)
    X_WG = np.eye(4)
    X_WG[:3, 3] = [0.03, 0.04, 0.0]
    flow = ground_truth_flow(pts, X_WO, X_WG, mask)
    np.testing.assert_allclose(flow, [[0.03, 0.04, 0], [0.03, 0.04, 0], [0, 0, 0]], atol=1e-7)
    assert abs(mean_flow_distance(flow, mask) - 0.05) < 1e-7
    # 90 degrees about z: (0.1,0,0) -> (0,0.1,0), flow norm 0.1*sqrt(2) at both points.
    X_WG = np.eye(4)
    X_WG[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    flow = ground_truth_flow(pts, X_WO, X_WG, mask)
    np.testing.assert_allclose(flow[0], [-0.1, 0.1, 0.0], atol=1e-7)
    np.testing.assert_allclose(mean_flow_distance(flow, mask), 0.1 * np.sqrt(2), atol=1e-7)


def test_observation_noise_options_are_seeded_and_bounded():
    from hacman_drake.perception.point_cloud import add_point_noise, apply_depth_dropout

    depth = np.ones((40, 60), np.float32)
    out = apply_depth_dropout(depth, patches=3, size=5, rng=np.random.default_rng(0))
    assert 0 < (out == 0).sum() <= 3 * 25 and (depth == 1).all()  # input untouched
    np.testing.assert_array_equal(out, apply_depth_dropout(depth, 3, 5, np.random.default_rng(0)))
    obs = Observation.empty(6)
    obs.valid_n[:4] = 1.0
    noisy = add_point_noise(obs.copy(), 0.01, np.random.default_rng(1))
    assert np.all(noisy.points_n3[4:] == 0) and 0.001 < np.abs(noisy.points_n3[:4]).mean() < 0.03


def _voxel_reference(points, voxel, tags):
    """The sort-based downsample (np.unique over 3-D cells) that voxel_downsample must reproduce."""
    cells = np.floor(points / voxel + 0.5).astype(np.int64)
    _, first, inverse, counts = np.unique(cells, axis=0, return_index=True, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    centres = np.stack([np.bincount(inverse, weights=points[:, k]) for k in range(3)], axis=1) / counts[:, None]
    return centres, tags[first]


def test_voxel_downsample_dense_and_sparse_grids_match_the_sort_based_reference():
    rng = np.random.default_rng(3)
    compact = rng.normal(0.0, 0.02, size=(5000, 3))  # few cells per point: the bincount path
    sparse = np.r_[compact[:50], [[3.0, -2.0, 1.0]]]  # a far outlier makes the grid huge: the sort path
    for pts in (compact, sparse):
        tags = rng.integers(0, 3, len(pts))
        got, got_tags = voxel_downsample(pts, VOXEL, tags)
        want, want_tags = _voxel_reference(pts, VOXEL, tags)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(got_tags, want_tags)
