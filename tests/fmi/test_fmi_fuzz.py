"""Property-based fuzzing of FMI call sequences against the five project FMUs
(fmi_fuzz.py, in a subprocess: a crash of the host fails the test with the sequence that
crashed it).  About 200 sequences per FMU, some 20 s.  The seed is random, printed on
failure; FMI_FUZZ_SEED=<seed> reruns one."""
import os
import random
import re
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
EXAMPLES = 200


def test_random_fmi_call_sequences_get_the_standard_answers(project_fmus, tmp_path):
    seed = int(os.environ.get("FMI_FUZZ_SEED", random.randrange(2 ** 32)))
    trace = tmp_path / "sequence.txt"
    args = [str(seed), str(EXAMPLES), str(trace)]
    for fmu, unzip in project_fmus.values():
        args += [fmu, unzip]
    proc = subprocess.run([sys.executable, str(HERE / "fmi_fuzz.py"), *args], cwd=HERE,
                          capture_output=True, text=True, timeout=900)
    where = f"FMI_FUZZ_SEED={seed}"
    if proc.returncode < 0:
        raise AssertionError(f"{where}: the host died with signal {-proc.returncode} in the "
                             f"sequence\n{trace.read_text()}\n{proc.stderr[-2000:]}")
    assert proc.returncode == 0, f"{where}:\n{proc.stdout[-3000:]}\n{proc.stderr[-6000:]}"
    accepted = re.findall(r"(\S+): \d+ sequences ok; doSteps with finite inputs: (\d+) accepted",
                          proc.stdout)
    assert len(accepted) == len(project_fmus), proc.stdout
    assert all(int(n) > 0 for _, n in accepted), f"{where}: no step taken: {proc.stdout}"
