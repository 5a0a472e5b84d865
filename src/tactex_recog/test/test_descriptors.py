import numpy as np
import trimesh

from tactex_recog.descriptors import DescriptorConfig, d2_and_angles, spherical_harmonic_spectrum


def _blocks(mesh):
    config = DescriptorConfig(samples=4000, pairs=40000)
    points, faces = trimesh.sample.sample_surface(mesh, config.samples, seed=1)
    d2, angles = d2_and_angles(points, mesh.face_normals[faces], config)
    return d2, angles, spherical_harmonic_spectrum(points, config)


def test_descriptors_are_invariant_to_pose_and_tell_shapes_apart(rng, synthetic):
    box = synthetic.shapes['box']()
    reference = _blocks(box)
    moved = _blocks(synthetic.posed(box, rng))
    other = _blocks(synthetic.shapes['cylinder']())
    for ref, same, different in zip(reference, moved, other):
        scale = np.abs(ref).sum()
        assert np.abs(ref - same).sum() / scale < 0.5 * np.abs(ref - different).sum() / scale


def test_histograms_are_distributions(rng, synthetic):
    d2, angles, spectrum = _blocks(synthetic.shapes['sphere']())
    np.testing.assert_allclose(d2.sum(), 1.0)
    np.testing.assert_allclose(angles.sum(), 1.0)
    # Pairs farther apart than the histogram's range (a 37 cm diagonal against d2_max) still count, in its last bin.
    large, _, _ = _blocks(trimesh.creation.box(extents=(0.3, 0.2, 0.1)))
    assert DescriptorConfig().d2_max < 0.37
    np.testing.assert_allclose(large.sum(), 1.0)
    assert large[-1] > large[-2] > 0
    # A sphere's surface sits on one shell radius: its spectrum concentrates there, in degree 0.
    shells = spectrum.reshape(DescriptorConfig().shells, -1)
    assert shells[:, 0].argmax() == int(0.04 / (0.12 / 8))
    assert shells[:, 0].max() > 5 * shells[:, 1:].max()
