"""Two callers asking for one demo set at once: one generates, the other waits and loads it."""
import threading
import time

from rrl_bench.demos import generate as gen


def test_concurrent_get_demos_generate_once(tmp_path, monkeypatch):
    real, calls = gen.generate_demos, []

    def slow_generate(cfg, progress=False):
        calls.append(cfg)
        time.sleep(0.5)  # long enough that the second caller arrives while the first generates
        return real(cfg, progress)

    monkeypatch.setattr(gen, "generate_demos", slow_generate)
    results = [None, None]

    def ask(i):  # flock conflicts between separate open()s, so threads stand in for processes
        results[i] = gen.get_demos("mjrl/reacher", 1, seed=7, cache_dir=tmp_path)

    threads = [threading.Thread(target=ask, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1
    assert results[0].episodes[0].seed == results[1].episodes[0].seed
    assert (results[0].episodes[0].actions == results[1].episodes[0].actions).all()
    assert len(list(tmp_path.glob("*.h5"))) == 1


def test_parallel_generation_leaves_no_worker_behind():
    import multiprocessing

    before = {p.pid for p in multiprocessing.active_children()}
    gen.generate_demos(gen.GenerateConfig("mjrl/reacher", 1, seed=2, workers=2))  # stops after the first wave
    assert {p.pid for p in multiprocessing.active_children()} - before == set()
