"""What a parity test claims, stated at the test and asserted at what was measured.

Each test keeps a table of Claims keyed by the profile compared against, and where the
figures differ between drivers, by "profile/driver" ("exact/softpipe"); the driver is
named by the profile it matches (Renderer.profile.name: llvmpipe, softpipe, or exact for a
driver without a profile of its own). The figures were measured with
`python -m pytest tests/parity -s` (its "measured" lines) on Mesa 22.3.6 llvmpipe (EGL and
OSMesa give the same frames) and softpipe, and are stated a little looser than measured,
never at the policy's ceiling. A driver without a profile is held to the `exact` figures:
a failure there is a finding to measure, not proof of a bug in the reference.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Claim:
    """color: the largest colour difference (unorm8) outside ambiguous pixels; equal: the
    smallest share of those pixels exactly equal, in %; ambiguous: the largest share of
    ambiguous pixels, in %; depth: the largest depth difference (24-bit units) where both
    drew the same triangle, or None where only the derived per-pixel bound holds (the
    `exact` profile)."""

    color: int = 0
    equal: float = 100.0
    ambiguous: float = 0.0
    depth: int | None = 0


def claim_for(table: dict, renderer, profile) -> Claim:
    """The row of `table` for this profile on this driver."""
    for key in (f"{profile.name}/{renderer.profile.name}", profile.name):
        if key in table:
            return table[key]
    raise KeyError(
        f"no claim for profile {profile.name!r} on {renderer.info.renderer}; the table has {', '.join(table)}"
    )


def check(report, claim: Claim, name: str):
    """Assert the report's figures against the claim (compare has already checked the
    colour bound and the depth bound outside ambiguous pixels)."""
    problems = []
    if report.color_max_diff > claim.color:
        problems.append(f"colour max {report.color_max_diff} > {claim.color}")
    if 100 * report.color_exact_fraction < claim.equal:
        problems.append(f"{100 * report.color_exact_fraction:.3f}% exactly equal < {claim.equal}%")
    if 100 * report.ambiguous_fraction > claim.ambiguous:
        problems.append(f"ambiguous {100 * report.ambiguous_fraction:.3f}% > {claim.ambiguous}%")
    if claim.depth is not None and report.depth_max_diff > claim.depth:
        problems.append(f"depth max {report.depth_max_diff} > {claim.depth}")
    assert not problems, f"{name}: " + "; ".join(problems)


def table(rows: dict) -> dict:
    """{profile key: (color, equal, ambiguous)} -> {profile key: Claim}, depth bit-equal
    (0) under a driver's own profile and within the derived bound under exact."""
    return {key: Claim(c, e, a, depth=None if key.startswith("exact") else 0) for key, (c, e, a) in rows.items()}
