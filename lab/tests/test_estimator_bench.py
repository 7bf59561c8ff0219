"""The estimator bench's helpers compute what they say (how fast is printed by make bench)."""

import os
import time

from rovnav_lab import estimator_bench as eb


def test_in_process_measures_every_stage():
    r = eb.in_process(n=200)
    assert set(r) >= {"decode_generic_us", "decode_msgspec_us", "thesis_filterpy_us",
                      "thesis_floats_us", "update_thesis_us", "step_eskf_model_us", "encode_state_us",
                      "update_eskf_model_cpu_us", "step_thesis_cpu_us"}
    assert all(v > 0.0 for v in r.values())


def test_process_cpu_finds_a_descendant_by_module_and_counts_its_time():
    with eb.busy_processes(1) as procs:
        cpu = eb.ProcessCpu(os.getpid(), "while True: pass")
        assert cpu.pid == procs[0].pid
        before = cpu.seconds()
        time.sleep(0.5)
        assert cpu.seconds() > before
    assert eb.ProcessCpu(os.getpid(), "no such module").pid is None
    assert eb.ProcessCpu(os.getpid(), None).seconds() > 0.0  # the root itself
