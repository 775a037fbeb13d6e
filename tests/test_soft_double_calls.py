"""scripts/soft_double_calls.py (the firmware's check that the f32 step computes no double) on a
hand-written disassembly: what it follows, what it counts, what it flags."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "soft_double_calls.py"
_spec = importlib.util.spec_from_file_location("soft_double_calls", SCRIPT)
assert _spec is not None and _spec.loader is not None
sdc = importlib.util.module_from_spec(_spec)
sys.modules["soft_double_calls"] = sdc
_spec.loader.exec_module(sdc)

DISASSEMBLY = """
00001000 <step_f32>:
    1000:	vmul.f32	s0, s0, s1
    1004:	bl	1100 <helper>
    1008:	bne.n	1000 <step_f32>
    100a:	beq.w	1010 <step_f32+0x10>
    100e:	b.w	1200 <tail>
    1010:	bx	lr

00001100 <helper>:
    1100:	vadd.f32	s0, s0, s1
    1104:	bx	lr

00001200 <tail>:
    1200:	pop	{r4, pc}

00001300 <step_f64>:
    1300:	bl	1400 <__aeabi_dmul>
    1304:	bl	1400 <__aeabi_dmul>
    1308:	bl	1500 <__aeabi_f2d>
    130c:	blx	r3
    130e:	bx	lr

00001400 <__aeabi_dmul>:
    1400:	bl	1300 <step_f64>

00001500 <__aeabi_f2d>:
    1500:	bx	lr

00001600 <unreached>:
    1600:	bl	1400 <__aeabi_dmul>
"""


def test_follows_calls_and_tail_calls_not_local_branches() -> None:
    funcs = sdc.parse(DISASSEMBLY)
    assert funcs["step_f32"].calls == ["helper", "tail"]
    seen, soft, indirect = sdc.reach(funcs, "step_f32")
    assert sorted(seen) == ["helper", "step_f32", "tail"]
    assert not soft and indirect == 0


def test_counts_call_sites_of_soft_double_routines_and_indirect_calls() -> None:
    seen, soft, indirect = sdc.reach(sdc.parse(DISASSEMBLY), "step_f64")
    assert dict(soft) == {"__aeabi_dmul": 2, "__aeabi_f2d": 1}
    assert indirect == 1
    assert "unreached" not in seen and "__aeabi_dmul" not in seen  # routines are not descended into


def test_require_zero_fails_on_a_soft_double_call(monkeypatch, capsys) -> None:
    monkeypatch.setattr(sdc, "disassemble", lambda elf, objdump: sdc.parse(DISASSEMBLY))
    assert sdc.main(["x.elf", "step_f32", "--require-zero", "step_f32"]) == 0
    assert sdc.main(["x.elf", "step_f32", "--require-zero", "step_f64"]) == 1
    out = capsys.readouterr()
    assert "step_f64: soft_double_calls=3 indirect_calls=1" in out.out
    assert "FAIL: step_f64" in out.err
