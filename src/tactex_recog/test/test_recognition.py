import json

import numpy as np
import pytest

from tactex_recog.recognition import ModelDatabase, tactile_model


@pytest.fixture(scope='module')
def database(synthetic):
    rng = np.random.default_rng(11)
    db = ModelDatabase()
    for label, make in synthetic.shapes.items():
        for _ in range(2):
            points, normals = synthetic.mesh_samples(synthetic.posed(make(), rng), 250, rng)
            db.add(label, tactile_model(points, normals).descriptor, source='synthetic')
    return db


def test_recognises_unseen_poses(database, synthetic):
    rng = np.random.default_rng(12)
    for label, make in synthetic.shapes.items():
        points, normals = synthetic.mesh_samples(synthetic.posed(make(), rng), 250, rng)
        result = database.recognize(tactile_model(points, normals).descriptor)
        assert result.label == label
        assert 1.0 / len(synthetic.shapes) < result.confidence <= 1.0
        assert [r[0] for r in result.ranking][0] == label and len(result.ranking) == len(synthetic.shapes)
        distances = [r[2] for r in result.ranking]
        assert distances == sorted(distances)


def test_database_round_trip(database, tmp_path, synthetic):
    path = tmp_path / 'db.json'
    database.save(path)
    loaded = ModelDatabase.load(path)
    assert loaded.labels == database.labels == sorted(synthetic.shapes)
    probe = database.entries[0]['descriptor']
    assert loaded.recognize(probe).ranking == database.recognize(probe).ranking


def test_load_rejects_bad_files(database, tmp_path):
    with pytest.raises(ValueError, match='not found'):
        ModelDatabase.load(tmp_path / 'missing.json')
    (tmp_path / 'junk.json').write_text('{not json')
    with pytest.raises(ValueError, match='JSON'):
        ModelDatabase.load(tmp_path / 'junk.json')
    (tmp_path / 'other.json').write_text(json.dumps({'format': 'something else'}))
    with pytest.raises(ValueError, match='not a tactex'):
        ModelDatabase.load(tmp_path / 'other.json')
    database.save(tmp_path / 'db.json')
    data = json.loads((tmp_path / 'db.json').read_text())
    data['entries'][0]['descriptor']['d2'][0] = None
    (tmp_path / 'broken.json').write_text(json.dumps(data))
    with pytest.raises(ValueError, match='entry 0'):
        ModelDatabase.load(tmp_path / 'broken.json')
    # the wrong kind of JSON value where a list or a mapping goes: still a ValueError (a node's one-line exit 2)
    for key, value, message in (('entries', 5, 'entries must be a list'), ('entries', None, 'entries must be a list'),
                                ('weights', list(data['weights']), 'weights must give'), ('entries', [7], 'entry 0')):
        (tmp_path / 'shape.json').write_text(json.dumps({**data, key: value}))
        with pytest.raises(ValueError, match=message):
            ModelDatabase.load(tmp_path / 'shape.json')


def test_empty_database_and_bad_points():
    with pytest.raises(ValueError, match='empty'):
        ModelDatabase().recognize(None)
    with pytest.raises(ValueError, match='at least'):
        tactile_model(np.zeros((5, 3)), np.ones((5, 3)))
