"""The suite's warning policy (``filterwarnings`` in pyproject.toml): a deprecation or a
numpy warning raised from the project's own code is an error, one from a third-party
package stays a warning."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.cpu


def warn_from(module: str, category: type[Warning]) -> None:
    """Raise ``category`` as code of ``module`` would (the filter matches the module the
    warning is attributed to, the one whose code called ``warnings.warn``)."""
    code = compile("import warnings\nwarnings.warn('old API', CATEGORY)", f"<{module}>", "exec")
    exec(code, {"__name__": module, "CATEGORY": category})


@pytest.mark.parametrize("module", ["vkengine.api", "vkengine.rendering.culling",
                                    "generator.ply"])
@pytest.mark.parametrize("category", [DeprecationWarning, FutureWarning, RuntimeWarning])
def test_own_code_warnings_fail(module: str, category: type[Warning]) -> None:
    with pytest.raises(category):
        warn_from(module, category)


def test_third_party_warnings_stay_warnings() -> None:
    # Under the suite's filters as they are (no catch_warnings: pytest.warns would replace
    # them): a filter too broad, "error::DeprecationWarning", raises here.
    warn_from("somelibrary.module", DeprecationWarning)


def test_numpy_runtime_warning_in_own_code_fails() -> None:
    code = compile("import numpy as np\nnp.float32(1e38) * np.float32(1e38)", "<vkengine.x>",
                   "exec")
    with pytest.raises(RuntimeWarning):
        exec(code, {"__name__": "vkengine.lod", "np": np})
