"""Start-up imports only what the command needs: ``optcal --help`` and ``import optcal`` load
neither numpy nor CasADi; the public API still resolves every name."""
from __future__ import annotations

import subprocess
import sys

import pytest

HEAVY = ("numpy", "scipy", "casadi", "yaml")


def _loaded_after(code: str) -> set:
    probe = f"import sys\n{code}\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return set(done.stderr.split())


def test_help_loads_no_numerics():
    code = "from optcal.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass"
    assert _loaded_after(code) == set()


def test_import_optcal_is_light_and_the_api_resolves():
    assert _loaded_after("import optcal") == set()
    import optcal

    for name in optcal.__all__:
        assert getattr(optcal, name) is not None
    with pytest.raises(AttributeError):
        optcal.not_a_name  # noqa: B018


def test_a_command_loads_only_its_module():
    own = ("optcal.cli.info", "optcal.cli.common", "optcal.cli.arguments")
    code = ("from optcal.cli import main\ntry:\n    main(['info', '--help'])\nexcept SystemExit:\n    pass\n"
            f"print(' '.join(m for m in sys.modules if m.startswith('optcal.cli.') and m not in {own!r}),"
            " file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", "import sys\n" + code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stderr.strip() == ""
