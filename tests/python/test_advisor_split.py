"""The advisor and the scenes depend in one direction only: each scene
declares its model levels and checks its own results (levels, at_level,
checks), the advisor keeps the criteria and chooses, and imports no scene.
What a scene's checks return is what model="auto" records."""

import ast
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import granular
from granular import advisor
from granular.advisor import LeveledScene, ModelSelectionWarning, model_selection

BEADS = granular.materials.get("glass_beads")
DILATANT = BEADS.replace(phi_max=0.64, phi_min=0.44)  # compressibility shows at the chute's wall
SCENES = Path(granular.scenes.__file__).parent
SCENE_MODULES = ("vertical_chute", "shear_cell", "inclined_chute")


def run_python(code):
    env = dict(os.environ)
    # A child of an mpirun rank must not try to join that job.
    for k in list(env):
        if k.startswith(("OMPI_COMM_WORLD", "PMIX_", "OMPI_MCA_orte", "OMPI_MCA_ess")):
            env.pop(k)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip().splitlines()[-1]


def imports(path):
    """(module imported, inside a function) for every import in a file;
    ``from a import b`` counts as a.b as well as a."""
    tree = ast.parse(Path(path).read_text())
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                found.extend((a.name, inner) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and child.level == 0:
                found.append((child.module, inner))
                found.extend((f"{child.module}.{a.name}", inner) for a in child.names)
            visit(child, inner)

    visit(tree, False)
    return found


def test_the_advisor_module_imports_no_scene():
    bad = [m for m, _ in imports(advisor.__file__) if m == "granular.scenes" or m.startswith("granular.scenes.")]
    assert bad == [], f"granular/advisor.py imports {bad}"


def test_no_scene_imports_the_advisor_inside_a_function():
    # A function-level import is how a cycle is hidden; the scenes import
    # the advisor at module level, the advisor none of them.
    for path in sorted(SCENES.glob("*.py")):
        late = [m for m, inner in imports(path) if inner and m in ("granular.advisor", "granular.advisor.solve_auto")]
        assert late == [], f"{path.name} imports the advisor inside a function: {late}"
    assert ("granular.advisor", False) in imports(SCENES / "vertical_chute.py")


def test_importing_the_advisor_loads_no_scene():
    # `import granular` loads the scenes; with them (and the advisor) removed
    # from sys.modules, a fresh import of the advisor must not load them back.
    out = run_python(
        "import importlib, sys, granular\n"
        "for name in [m for m in sys.modules if m.startswith('granular.scenes') or m == 'granular.advisor']:\n"
        "    del sys.modules[name]\n"
        "importlib.import_module('granular.advisor')\n"
        "print(sorted(m for m in sys.modules if m.startswith('granular.scenes')))"
    )
    assert out == "[]", f"import granular.advisor loaded {out}"


def test_each_scene_declares_its_levels():
    chute = granular.VerticalChute(BEADS, wall_friction=0.5)
    cell = granular.ShearCellProfile(BEADS)
    incline = granular.InclinedChute(BEADS, depth=0.01, angle=25.0)
    expected = {
        chute: ("mu_i", "phi_closure", "granular_temperature"),
        cell: ("mu_i", "phi_closure", "granular_temperature"),
        incline: ("mu_i", "phi_closure", "yield_stress"),
    }
    for scene, levels in expected.items():
        assert isinstance(scene, LeveledScene) and scene.levels == levels
        assert scene.at_level("mu_i") is scene
        other = scene.at_level("phi_closure")
        assert type(other) is type(scene) and other.model == "phi_closure" and scene.model == "mu_i"
        with pytest.raises(ValueError, match=r"level = 'mu_j' is not one of"):
            scene.at_level("mu_j")
    assert not isinstance(granular.Silo(), LeveledScene)
    with pytest.raises(TypeError, match="got Silo"):
        granular.advise(granular.Silo())
    # What a level lacks is a ValueError naming it.
    with pytest.raises(ValueError, match="temperature constants"):
        cell.at_level("granular_temperature")
    with pytest.raises(ValueError, match="no yield-stress constants"):
        incline.at_level("yield_stress")
    with pytest.raises(ValueError, match="imposed pressure"):
        granular.VerticalChute("silo_hopper", wall="no_slip", model="granular_temperature").at_level(
            "granular_temperature", flow_rate=1.0
        )
    ys = granular.InclinedChute("dem_yield_stress", depth=0.01, angle=22.0, model="yield_stress", cells=80)
    assert ys.yield_stress_incline.model.mu_y == 0.37 and ys.yield_stress_incline.base_energy == "insulated"
    with pytest.raises(ValueError, match="needs model='yield_stress'"):
        incline.yield_stress_incline
    with pytest.raises(AttributeError):
        ys.yield_stress_incline = None  # read only


def test_chute_checks_are_what_auto_records():
    scene = granular.VerticalChute(DILATANT, half_width=0.02, wall="coulomb", wall_friction=0.55, model="auto")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelSelectionWarning)
        r = scene.solve(flow_rate=300.0)
    first, second = model_selection(r)["tried"]
    assert (first["model"], second["model"]) == ("mu_i", "phi_closure")
    mu_i = scene.at_level("mu_i")
    own = mu_i.checks(mu_i.solve(flow_rate=300.0))
    assert own == first["criteria"] and own["solid_fraction_variation"]["passed"] is False
    # The level that was kept, checked from the auto chute on the auto result.
    assert scene.checks(r) == second["criteria"] and "solid_fraction_variation" not in second["criteria"]
    assert scene.at_level("phi_closure").checks(r) == second["criteria"]
    with pytest.raises(ValueError, match="the result is of the 'phi_closure' level"):
        mu_i.checks(r)


def test_shear_cell_checks_are_what_auto_records():
    coarse = BEADS.replace(d=2e-3)  # a sheared layer under 5 d, no temperature level to relax it
    with pytest.warns(ModelSelectionWarning, match="granular_temperature would relax it but is not available"):
        r = granular.ShearCellProfile(coarse, gap=0.01, model="auto").solve()
    (only,) = model_selection(r)["tried"]
    cell = granular.ShearCellProfile(coarse, gap=0.01)  # frictionless sidewalls 5 grains apart
    own = cell.checks(cell.solve())
    assert own == only["criteria"] and own["sheared_thickness_d"]["passed"] is False
    z = r["z"][r["shear_rate"] > 0]
    assert own["sheared_thickness_d"]["value"] == pytest.approx((z.max() - z.min()) / coarse.d)


def test_incline_checks_are_what_the_advice_records():
    incline = granular.InclinedChute(BEADS, depth=0.01, angle=25.0)
    a = granular.advise(incline, length=0.5)
    own = incline.checks(incline.solve())
    assert own == {k: a.criteria[k] for k in own} and set(own) == {"solid_fraction_variation", "sheared_thickness_d"}
    assert incline.context_checks({"length": 0.5}, a.estimate) == {
        k: a.criteria[k] for k in ("gas_drag_to_weight", "development_length", "hysteresis_band")
    }
    with pytest.raises(ValueError, match="not offered for InclinedChute"):
        advisor.solve_auto(incline)


class Levelled:
    """Only levels, at_level, checks (and solve): no granular scene."""

    def __init__(self, scene):
        self.scene = scene

    @property
    def levels(self):
        return self.scene.levels

    def at_level(self, level):
        return Levelled(self.scene.at_level(level))

    def checks(self, result):
        return self.scene.checks(result)

    def solve(self):
        return self.scene.solve()


def test_the_advisor_works_on_any_levelled_object():
    cell = granular.ShearCellProfile(BEADS.replace(d=2e-3), gap=0.01)
    plain, real = granular.advise(Levelled(cell)), granular.advise(cell)
    assert (plain.scene, plain.model, plain.levels, plain.needed) == ("Levelled", real.model, real.levels, real.needed)
    assert {k: plain.criteria[k] for k in cell.checks(real.estimate)} == cell.checks(real.estimate)
    assert "gas_drag_to_weight" not in plain.criteria  # no context checks offered
    with pytest.raises(ValueError, match="outputs \\['creep'\\] are not known for Levelled"):
        granular.advise(Levelled(cell), outputs="creep")
    with pytest.warns(ModelSelectionWarning, match="Levelled model='auto'"):
        r = advisor.solve_auto(Levelled(cell))
    np.testing.assert_array_equal(r["u"], cell.solve()["u"])
    assert model_selection(r)["tried"][0]["criteria"] == cell.checks(r)
