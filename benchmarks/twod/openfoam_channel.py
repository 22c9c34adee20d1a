"""The Bingham Poiseuille channel as an OpenFOAM case, for the peer
benchmark (bench_bingham_peer.py): write the case, run it, read the result.

The channel: walls at y = -1/2 and +1/2, periodic along x (cyclic patches,
a few square cells), one cell deep with empty front and back; laminar,
steady, solved by simpleFoam (SIMPLEC). The fluid is OpenFOAM's
HerschelBulkley viscosity model with n = 1 (Bingham):

    nu = min(nu0, (tau0 + k sr) / sr),   sr = sqrt(2) |symm(grad U)|,

so that nu0 caps the viscosity where the shear rate is below tau0 / (nu0 -
k). The driving pressure gradient G is a uniform explicit momentum source
(vectorSemiImplicitSource, volumeMode specific, G per unit volume; density
1, so kinematic and dynamic quantities coincide).

OpenFOAM is found on PATH (simpleFoam); its project folder (WM_PROJECT_DIR,
the one holding etc/controlDict) is taken from the environment or looked
for where the distributions put it (Debian: /usr/share/openfoam). The
applications run with WM_PROJECT_DIR set; no bashrc needs sourcing.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from pathlib import Path
from typing import Optional

import numpy as np

HEADER = """FoamFile
{{
    version     2.0;
    format      ascii;
    class       {cls};
    location    "{location}";
    object      {obj};
}}
"""

DEFAULTS_NOTE = (
    "SIMPLEC with U relaxed by 0.99999, the momentum equation solved to 0.01 of its initial residual (PBiCGStab + "
    "DILU; solving it to round-off took as many SIMPLE iterations and twice the time), GAMG for p. "
    "SIMPLE's implicit under-relaxation adds (1/alpha - 1) of the diagonal, a pseudo-time "
    "step of about alpha h^2 / (2 (1 - alpha) nu): where the viscosity sits at its cap nu0 = 1e3 (the plug, and "
    "the whole channel at rest, where SIMPLE starts) that step is a thousandth of the yielded fluid's, and the "
    "plug accelerates over ~nu0 / (1 - alpha) steps. With the tutorials' 0.9 (and their smoother) the channel at "
    "Ny = 40 had not converged after 200000 iterations; 0.999, 0.9999 and 0.99999 (solved to round-off) took "
    "3619, 433 and 143."
)

# The settings of OpenFOAM's steady incompressible tutorials (SIMPLEC, U
# relaxed by 0.9, a symmetric Gauss-Seidel smoother to 0.1 of the residual).
TUTORIAL = {"velocity_solver": "smooth", "velocity_rel_tol": 0.1, "relaxation": 0.9, "consistent": True}

PROJECT_DIRS = ("/usr/share/openfoam", "/usr/lib/openfoam/openfoam", "/opt/openfoam")


def find_openfoam() -> Optional[dict]:
    """{"simpleFoam": path, "project_dir": WM_PROJECT_DIR, "version": ...}, or
    None where simpleFoam is not on PATH or no project folder is found."""
    exe = shutil.which("simpleFoam")
    if exe is None:
        return None
    candidates = [os.environ.get("WM_PROJECT_DIR", "")] + list(PROJECT_DIRS)
    for root in ("/usr/lib/openfoam", "/opt"):
        if Path(root).is_dir():
            candidates += sorted(str(p) for p in Path(root).glob("openfoam*"))
    project = next((c for c in candidates if c and (Path(c) / "etc" / "controlDict").is_file()), None)
    if project is None:
        return None
    info = {"simpleFoam": exe, "project_dir": project, "version": None}
    try:
        out = subprocess.run(
            [exe, "-help"], capture_output=True, text=True, timeout=60, env=environment(project)
        ).stdout
        m = re.search(r"Using:\s*OpenFOAM-\S*\s*\((\d+)\)", out)
        b = re.search(r"Build:.*patch=(\d+)", out)
        info["version"] = (f"v{m.group(1)}" + (f" (patch {b.group(1)})" if b else "")) if m else None
    except (OSError, subprocess.SubprocessError):
        pass
    if info["version"] is None:
        api = Path(project) / "META-INFO" / "api-info"
        info["version"] = api.read_text().strip() if api.is_file() else None
    return info


def environment(project_dir: str) -> dict:
    """The environment the applications run in: WM_PROJECT_DIR, one thread,
    Open MPI allowed to run as root and to oversubscribe, no variables of an
    enclosing mpirun."""
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("OMPI_COMM_WORLD", "PMIX_", "OMPI_MCA_orte", "OMPI_MCA_ess", "OMPI_FILE"))
    }
    env.update(
        WM_PROJECT_DIR=project_dir,
        OMP_NUM_THREADS="1",
        OMPI_ALLOW_RUN_AS_ROOT="1",
        OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
        OMPI_MCA_rmaps_base_oversubscribe="1",
    )
    return env


def _file(path: Path, cls: str, obj: str, body: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    location = path.parent.name
    path.write_text(HEADER.format(cls=cls, location=location, obj=obj) + "\n" + body.strip() + "\n")


def write_case(
    case: Path,
    ny: int,
    nx: int = 1,
    plastic_viscosity: float = 1.0,
    yield_stress: float = 0.1,
    viscosity_cap: float = 1e3,
    gradient: float = 1.0,
    ranks: int = 1,
    max_iterations: int = 200000,
    residual: float = 1e-9,
    velocity_solver: str = "pbicgstab",
    velocity_rel_tol: float = 0.01,
    relaxation: float = 0.99999,
    consistent: bool = True,
    pressure_relaxation: float = 1.0,
) -> Path:
    """Write the case into ``case`` (made anew). Square cells of side h = 1/ny:
    the channel is nx h long and h deep (nx = 1 as in OpenFOAM's
    planarPoiseuille tutorial: one column, its cyclic faces coupled to
    itself). SIMPLE stops where the initial residual of Ux falls below
    ``residual`` (or after ``max_iterations``). The momentum equation:
    ``velocity_solver`` "pbicgstab" (PBiCGStab with DILU), "smooth"
    (symmetric Gauss-Seidel smoother, as in the tutorials) or "gamg"
    (algebraic multigrid), to ``velocity_rel_tol`` of its initial residual;
    U under-relaxed by ``relaxation`` (SIMPLEC where ``consistent``, the
    pressure relaxed by ``pressure_relaxation``). The defaults are the
    fastest found for this channel (DEFAULTS_NOTE); TUTORIAL holds the
    settings of OpenFOAM's tutorials."""
    case = Path(case)
    if case.exists():
        shutil.rmtree(case)
    h = 1.0 / ny
    lx = nx * h
    ym, yp = -0.5, 0.5
    _file(
        case / "system" / "blockMeshDict",
        "dictionary",
        "blockMeshDict",
        f"""
scale 1;
vertices
(
    (0 {ym} 0) ({lx!r} {ym} 0) ({lx!r} {yp} 0) (0 {yp} 0)
    (0 {ym} {h!r}) ({lx!r} {ym} {h!r}) ({lx!r} {yp} {h!r}) (0 {yp} {h!r})
);
blocks ( hex (0 1 2 3 4 5 6 7) ({nx} {ny} 1) simpleGrading (1 1 1) );
edges ();
boundary
(
    left   {{ type cyclic; neighbourPatch right; faces ((0 4 7 3)); }}
    right  {{ type cyclic; neighbourPatch left;  faces ((1 2 6 5)); }}
    walls  {{ type wall; faces ((0 1 5 4) (3 7 6 2)); }}
    frontAndBack {{ type empty; faces ((0 3 2 1) (4 5 6 7)); }}
);
mergePatchPairs ();
""",
    )
    _file(
        case / "system" / "controlDict",
        "dictionary",
        "controlDict",
        f"""
application     simpleFoam;
startFrom       startTime;
startTime       0;
stopAt          endTime;
endTime         {max_iterations};
deltaT          1;
writeControl    timeStep;
writeInterval   {max_iterations};
purgeWrite      0;
writeFormat     ascii;
writePrecision  16;
writeCompression off;
timeFormat      general;
timePrecision   8;
runTimeModifiable false;
functions
{{
    // SIMPLE's residualControl takes the largest component's residual, and
    // Uy (zero up to round-off) has a residual of round-off over round-off:
    // stop on the x component alone.
    converged
    {{
        type            runTimeControl;
        libs            ("libutilityFunctionObjects.so");
        conditions
        {{
            velocity
            {{
                type    equationInitialResidual;
                fields  (U.component(0));
                value   {residual!r};
                mode    minimum;
            }}
        }}
        satisfiedAction end;
    }}
}}
""",
    )
    _file(
        case / "system" / "fvSchemes",
        "dictionary",
        "fvSchemes",
        """
ddtSchemes      { default steadyState; }
gradSchemes     { default Gauss linear; }
divSchemes
{
    default         none;
    div(phi,U)      bounded Gauss linear;
    div((nuEff*dev2(T(grad(U))))) Gauss linear;
}
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes   { default corrected; }
""",
    )
    usolver = {
        "smooth": "solver smoothSolver; smoother symGaussSeidel;",
        "gamg": "solver GAMG; smoother GaussSeidel;",
        "pbicgstab": "solver PBiCGStab; preconditioner DILU;",
    }[velocity_solver]
    _file(
        case / "system" / "fvSolution",
        "dictionary",
        "fvSolution",
        f"""
solvers
{{
    p {{ solver GAMG; smoother GaussSeidel; tolerance 1e-14; relTol 0.01; }}
    U {{ {usolver} tolerance 1e-14; relTol {velocity_rel_tol!r}; }}
}}
SIMPLE
{{
    nNonOrthogonalCorrectors 0;
    consistent      {"yes" if consistent else "no"};
    pRefCell        0;
    pRefValue       0;
}}
relaxationFactors
{{
    equations {{ U {relaxation!r}; }}
    fields {{ p {pressure_relaxation!r}; }}
}}
""",
    )
    _file(
        case / "system" / "decomposeParDict",
        "dictionary",
        "decomposeParDict",
        f"""
numberOfSubdomains {ranks};
method          simple;
coeffs          {{ n (1 {ranks} 1); }}
""",
    )
    # HerschelBulkley with tau0 = 0 gives nu = 0 at rest (the first
    # iteration's singular matrix): the Newtonian check uses Newtonian.
    transport = (
        f"transportModel  Newtonian;\nnu  {plastic_viscosity!r};"
        if yield_stress == 0
        else f"""
transportModel  HerschelBulkley;
HerschelBulkleyCoeffs
{{
    k       {plastic_viscosity!r};
    n       1;
    tau0    {yield_stress!r};
    nu0     {viscosity_cap!r};
}}
"""
    )
    _file(case / "constant" / "transportProperties", "dictionary", "transportProperties", transport)
    _file(
        case / "constant" / "turbulenceProperties",
        "dictionary",
        "turbulenceProperties",
        """
simulationType  laminar;
""",
    )
    _file(
        case / "constant" / "fvOptions",
        "dictionary",
        "fvOptions",
        f"""
pressureGradient
{{
    type            vectorSemiImplicitSource;
    timeStart       0;
    duration        {10 * max_iterations};
    selectionMode   all;
    volumeMode      specific;
    injectionRateSuSp
    {{
        U           (({gradient!r} 0 0) 0);
    }}
}}
""",
    )
    _file(
        case / "0" / "U",
        "volVectorField",
        "U",
        """
dimensions      [0 1 -1 0 0 0 0];
internalField   uniform (0 0 0);
boundaryField
{
    walls        { type noSlip; }
    left         { type cyclic; }
    right        { type cyclic; }
    frontAndBack { type empty; }
}
""",
    )
    _file(
        case / "0" / "p",
        "volScalarField",
        "p",
        """
dimensions      [0 2 -2 0 0 0 0];
internalField   uniform 0;
boundaryField
{
    walls        { type zeroGradient; }
    left         { type cyclic; }
    right        { type cyclic; }
    frontAndBack { type empty; }
}
""",
    )
    (case / "case.foam").write_text("")
    return case


def _run(cmd, case: Path, env: dict, log: str, timeout: float) -> float:
    env = dict(env, PWD=str(case.resolve()))
    t0 = time.perf_counter()
    with open(case / log, "w") as f:
        r = subprocess.run(cmd, cwd=case, stdout=f, stderr=subprocess.STDOUT, env=env, timeout=timeout)
    elapsed = time.perf_counter() - t0
    if r.returncode != 0:
        tail = (case / log).read_text().strip().splitlines()[-12:]
        raise RuntimeError(f"{' '.join(cmd)} failed (rc {r.returncode}):\n" + "\n".join(tail))
    return elapsed


def run_case(case: Path, ranks: int = 1, openfoam: Optional[dict] = None, timeout: float = 3600.0) -> dict:
    """blockMesh, (decomposePar,) simpleFoam on ``ranks`` ranks: the wall time
    of each and of the whole (the process time the comparison uses), the
    SIMPLE iterations, whether the residual condition stopped it; for a parallel run
    reconstructPar afterwards (timed apart, not part of the whole)."""
    case = Path(case)
    openfoam = openfoam or find_openfoam()
    if openfoam is None:
        raise RuntimeError("OpenFOAM not found (no simpleFoam on PATH)")
    env = environment(openfoam["project_dir"])
    times = {"blockMesh_s": _run(["blockMesh"], case, env, "log.blockMesh", timeout)}
    if ranks > 1:
        times["decomposePar_s"] = _run(["decomposePar", "-force"], case, env, "log.decomposePar", timeout)
        cmd = ["mpirun", "-np", str(ranks), "--allow-run-as-root", "--oversubscribe", "simpleFoam", "-parallel"]
    else:
        cmd = ["simpleFoam"]
    times["simpleFoam_s"] = _run(cmd, case, env, "log.simpleFoam", timeout)
    wall = sum(times.values())
    if ranks > 1:
        times["reconstructPar_s"] = _run(["reconstructPar", "-latestTime"], case, env, "log.reconstructPar", timeout)
    log = (case / "log.simpleFoam").read_text()
    steps = re.findall(r"^Time = (\d+)\s*$", log, flags=re.M)
    converged = bool(
        re.search(r"SIMPLE solution converged in \d+ iterations", log)
        or re.search(r"condition satisfied\s+Stopping calculation", log)
    )
    exec_time = re.findall(r"ExecutionTime = ([\d.eE+-]+) s\s+ClockTime = ([\d.eE+-]+) s", log)
    u_res = re.findall(r"Solving for Ux, Initial residual = ([\d.eE+-]+)", log)
    return {
        "ranks": ranks,
        "wall_time_s": wall,
        **times,
        "iterations": int(steps[-1]) if steps else 0,
        "converged": converged,
        "final_Ux_initial_residual": float(u_res[-1]) if u_res else None,
        "simpleFoam_execution_time_s": float(exec_time[-1][0]) if exec_time else None,
    }


def latest_time(case: Path) -> Path:
    times = []
    for d in Path(case).iterdir():
        try:
            t = float(d.name)
        except ValueError:
            continue
        if d.is_dir() and t > 0 and (d / "U").is_file():
            times.append((t, d))
    if not times:
        raise RuntimeError(f"{case}: no time folder with U")
    return max(times)[1]


def read_internal_vectors(path: Path) -> np.ndarray:
    """The internalField of a volVectorField file (ascii), (ncells, 3)."""
    text = Path(path).read_text()
    m = re.search(r"internalField\s+nonuniform\s+List<vector>\s*(\d+)\s*\(", text)
    if m is None:
        u = re.search(r"internalField\s+uniform\s+\(([^)]*)\)", text)
        if u is None:
            raise RuntimeError(f"{path}: no internalField")
        return np.array([[float(v) for v in u.group(1).split()]])
    n = int(m.group(1))
    body = text[m.end() : text.index(")\n;", m.end())]
    vals = np.array(body.replace("(", " ").replace(")", " ").split(), float)
    if vals.size != 3 * n:
        raise RuntimeError(f"{path}: {vals.size} numbers for {n} vectors")
    return vals.reshape(n, 3)


def cell_centres(case: Path, openfoam: Optional[dict] = None) -> Optional[np.ndarray]:
    """The cell centres of the last time (postProcess -func writeCellCentres),
    (ncells, 3); None where that fails."""
    openfoam = openfoam or find_openfoam()
    t = latest_time(case)
    try:
        _run(
            ["postProcess", "-func", "writeCellCentres", "-time", t.name],
            Path(case),
            environment(openfoam["project_dir"]),
            "log.writeCellCentres",
            600.0,
        )
        return read_internal_vectors(t / "C")
    except (RuntimeError, OSError, subprocess.SubprocessError):
        return None


def read_velocity(case: Path, ny: int, nx: int, openfoam: Optional[dict] = None) -> dict:
    """Cell-centre velocity of the last time: u, v (ny, nx) and the cell-centre
    y (ny,), rows in increasing y. The centres are those OpenFOAM writes
    (writeCellCentres), else the uniform grid's in blockMesh's order (x
    fastest, then y)."""
    t = latest_time(case)
    U = read_internal_vectors(t / "U")
    if U.shape[0] != nx * ny:
        raise RuntimeError(f"{t / 'U'}: {U.shape[0]} cells, expected {nx * ny}")
    C = cell_centres(case, openfoam)
    if C is None:
        y = np.repeat(-0.5 + (np.arange(ny) + 0.5) / ny, nx)
        x = np.tile((np.arange(nx) + 0.5) / ny, ny)
        source = "uniform grid"
    else:
        x, y = C[:, 0], C[:, 1]
        source = "writeCellCentres"
    order = np.lexsort((x, y))
    return {
        "time": t.name,
        "u": U[order, 0].reshape(ny, nx),
        "v": U[order, 1].reshape(ny, nx),
        "y": y[order].reshape(ny, nx)[:, 0],
        "centres": source,
    }


def solve(case: Path, ny: int, nx: int = 1, ranks: int = 1, openfoam: Optional[dict] = None, **params) -> dict:
    """Write, run and read: the run's record (run_case) with the velocity."""
    write_case(case, ny, nx=nx, ranks=ranks, **params)
    rec = run_case(case, ranks=ranks, openfoam=openfoam)
    rec.update(read_velocity(case, ny, nx, openfoam))
    return rec
