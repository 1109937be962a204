"""Numba's cache is dropped when a law the kernels inline changes (pfdem.kernel_cache).

A miniature of pfdem's layout: a law module with an inlined function, and a kernel module
whose cached kernel inlines it. Numba alone keeps serving the kernel built from the old law
after the law's file changes; with the package's cache dropped on a changed digest, the
kernel is rebuilt from the new law.
"""

import subprocess
import sys
import textwrap

from pfdem.kernel_cache import drop_stale_cache

LAW = """
from numba import njit

@njit(cache=True, inline="always")
def law(x):
    return x + {step}
"""

KERNEL = """
from numba import njit
from minipkg.law import law

@njit(cache=True)
def kernel(x):
    return law(x)
"""


def kernel_of_one(tmp_path, drop: bool) -> float:
    """kernel(1.0) in a fresh interpreter, after drop_stale_cache on the package if ``drop``."""
    code = textwrap.dedent(f"""
        import sys
        from pathlib import Path
        sys.path.insert(0, {str(tmp_path)!r})
        if {drop}:
            from pfdem.kernel_cache import drop_stale_cache
            drop_stale_cache(Path({str(tmp_path / "minipkg")!r}))
        from minipkg.kernel import kernel
        print(kernel(1.0))
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return float(r.stdout)


def test_a_changed_law_rebuilds_the_cached_kernel_that_inlines_it(tmp_path):
    pkg = tmp_path / "minipkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "law.py").write_text(LAW.format(step="1.0"))
    (pkg / "kernel.py").write_text(KERNEL)
    assert kernel_of_one(tmp_path, drop=True) == 2.0
    assert list(pkg.rglob("*.nbi"))  # the kernel is cached

    (pkg / "law.py").write_text(LAW.format(step="2.0"))
    # What numba does by itself: the kernel's file did not change, so the old build is served.
    assert kernel_of_one(tmp_path, drop=False) == 2.0
    # The digest of the sources changed: the cache goes, and the kernel is built from the new law.
    assert kernel_of_one(tmp_path, drop=True) == 3.0
    # Unchanged sources keep the cache.
    assert list(pkg.rglob("*.nbi"))
    assert drop_stale_cache(pkg) is False
    assert list(pkg.rglob("*.nbi"))


WARM_THEN_RUN = textwrap.dedent("""
    import petsc4py
    petsc4py.init([])
    from mpi4py import MPI
    from pfdem.mesh import build_mesh
    from pfdem.partition import distribute
    from pfdem.scene import load_scene
    from pfdem.solver.kernels.contact import contact_forces
    from pfdem.solver.stepper import Simulation

    scene = load_scene("paper-baseline", ["t_end=1.5e-6", "geometry.h_outer=1.2e-3"])
    sim = Simulation(scene, distribute(build_mesh(scene), MPI.COMM_WORLD, overlap=4), MPI.COMM_WORLD)
    warmed = list(contact_forces.signatures)
    sim.run()
    assert sim.contact.on and sim.contact.evaluated > 0, "contact did not act"
    print(len(warmed), len(contact_forces.signatures))
""")


def test_the_warm_up_compiles_the_contact_kernel_the_run_calls():
    """Set-up compiles the pair kernel for the array types the time loop passes it: contact
    starting mid-run adds no compilation inside the loop (a fresh process: no test before it
    has compiled any variant)."""
    r = subprocess.run([sys.executable, "-c", WARM_THEN_RUN], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["1", "1"]
