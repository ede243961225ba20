"""Every near-accident test gets its own artefact cache (nearaccident.cache), never the user's."""

import pytest

from nearaccident.cache import ENV_VAR


@pytest.fixture(autouse=True)
def _private_artefact_cache(tmp_path, monkeypatch):
    monkeypatch.setenv(ENV_VAR, str(tmp_path / "artefact-cache"))
