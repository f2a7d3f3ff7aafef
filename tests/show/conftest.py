import pytest
from _showlib import write_library


@pytest.fixture
def lib_dir(tmp_path):
    """tmp_path with the synthetic library in tmp_path/lib (shows go in tmp_path)."""
    write_library(tmp_path / "lib")
    (tmp_path / "empty").mkdir()
    return tmp_path
