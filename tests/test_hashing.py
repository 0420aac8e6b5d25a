"""The one config hash keeps every stored string of the five copies it replaced."""
import hashlib
import json

from granflow.config import load_config
from granflow.hashing import config_hash, file_sha256


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def test_each_former_copy_gives_the_same_string():
    d = load_config("vibrated").model_dump(mode="json")
    # runner checkpoint key: full digest, default separators
    assert config_hash(d) == _sha(json.dumps(d, sort_keys=True))
    # particles.output.config_digest: 16 characters
    assert config_hash(d, length=16) == _sha(json.dumps(d, sort_keys=True))[:16]
    # sweep point hash: compact separators
    assert config_hash(d, compact=True) == _sha(json.dumps(d, sort_keys=True, separators=(",", ":")))
    # reproduce config_hash(*parts) and the sums key: non-JSON values by str
    parts = (d, {"x": 1}, object)
    assert config_hash(parts, length=16) == _sha(json.dumps(parts, sort_keys=True, default=str))[:16]


def test_file_sha256(tmp_path):
    p = tmp_path / "f.bin"
    p.write_bytes(b"x" * 3_000_000)
    assert file_sha256(p) == hashlib.sha256(b"x" * 3_000_000).hexdigest()
