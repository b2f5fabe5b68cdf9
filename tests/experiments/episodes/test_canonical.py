import hashlib
import math

import numpy as np
import pytest

from experiments.episodes.canonical import canonical_json, plain, stable_hash


def test_canonical_json_sorts_keys_and_drops_whitespace():
    assert canonical_json({"b": [1, 2.5], "a": True}) == '{"a":true,"b":[1,2.5]}'


def test_same_meaning_gives_same_hash():
    first = {"x": (1, 2), "y": {"q": np.float64(0.5), "p": np.int64(3)}}
    second = {"y": {"p": 3, "q": 0.5}, "x": [1, 2]}
    assert stable_hash(first) == stable_hash(second)


def test_hash_is_sha256_of_the_canonical_text():
    expected = hashlib.sha256(b'{"a":1,"b":[1,2]}').hexdigest()
    assert stable_hash({"b": [1, 2], "a": 1}, length=64) == expected
    assert stable_hash({"b": [1, 2], "a": 1}) == expected[:20]


def test_different_values_give_different_hashes():
    assert stable_hash({"rate": 0.01}) != stable_hash({"rate": 0.010000001})
    assert stable_hash({"n": 1}) != stable_hash({"n": True})


def test_values_without_a_json_form_are_refused():
    with pytest.raises(ValueError):
        plain({"rate": math.nan})
    with pytest.raises(TypeError):
        plain({"policy": object()})
