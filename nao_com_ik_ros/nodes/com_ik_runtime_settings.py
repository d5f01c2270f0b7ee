"""com_ik's parameters set while it runs (``ros2 param set``), without ROS.

:class:`ComIkRuntimeSettings` (a base of :class:`~.com_ik_controller.ComIkController`)
checks a candidate :class:`~.com_ik_settings.ComIkSettings` before the parameter service
answers and takes it on afterwards. Read-only parameters (the ``initial_*`` command, rate,
model, hip_yaw_pitch, autostart) are refused; ``feet`` and ``other_foot_yaw`` change the
stance in force, so they are answered only once that stance is known to be served: soles
apart, a posture the solver accepts, its COM projection at least ``min_support_margin``
inside the support polygon. A tolerance change rebuilds the solver; the rest take effect
at the next tick.
"""
from __future__ import annotations

from dataclasses import fields

from ..exceptions import InvalidInputError
from .com_ik_settings import ComIkSettings
from .stance_command import StanceCommand


class ComIkRuntimeSettings:
    """The parameter half of the controller (uses its settings, solver, stance and tick state)."""

    def _changed(self, settings: ComIkSettings) -> list[str]:
        old = self.settings
        return [f.name for f in fields(settings) if getattr(settings, f.name) != getattr(old, f.name)]

    def check_settings(self, settings: ComIkSettings) -> None:
        """Raise InvalidInputError (naming the parameter) if ``settings`` cannot be taken on now.

        Read-only parameters must not change; a changed ``feet`` or ``other_foot_yaw`` must
        give a stance whose soles are apart and which the solver accepts (one trial pass,
        as for the command topics).
        """
        settings.validate()
        changed = self._changed(settings)
        for name in changed:
            spec = next(f for f in fields(settings) if f.name == name).metadata.get("parameter")
            if spec is not None and spec.read_only:
                raise InvalidInputError(name, "is read-only: set it at start-up")
        stance_parameters = [n for n in ("feet", "other_foot_yaw") if n in changed]
        if stance_parameters:
            name = stance_parameters[0]
            try:
                stance = self._stance_with(settings.feet, settings.other_foot_yaw)
                stance.check_soles_apart(settings.model, name)
                self._trial(self._accepted_target, self.torso_rpy, stance)
            except InvalidInputError as exc:
                raise InvalidInputError(name, f"refused: {exc}") from exc
            self._check_stable(stance, settings.min_support_margin, name)

    def _check_stable(self, stance: StanceCommand, minimum: float, name: str) -> None:
        """Solve the command in force in ``stance`` (a parameter set is answered only once the
        change is known to be served: a posture below ``minimum`` would be refused at the
        tick, after ``ros2 param set`` had reported success)."""
        if self.joint_positions is None:
            return  # nothing served yet: the first posture is served whatever its margin
        result = self.solver.solve(**self._request(self._accepted_target, self.torso_rpy, stance),
                                   initial=self.last_result, upper_body=self.upper_body or None)
        margin = self._margin(result, stance)
        if margin is not None and margin < minimum:
            raise InvalidInputError(name, f"refused: the solved posture puts the COM projection "
                                          f"{1000.0 * margin:.1f} mm from the support polygon's "
                                          f"edge, below min_support_margin ({1000.0 * minimum:.1f} mm)")

    def apply_settings(self, settings: ComIkSettings) -> list[str]:
        """Take on ``settings`` (checked by :meth:`check_settings`) from the next tick on.

        Returns the names of the parameters that changed. A changed tolerance rebuilds the
        solver; a changed ``feet`` or ``other_foot_yaw`` changes the stance in force.
        """
        from ..solver import ComIkSolver  # noqa: PLC0415

        changed = self._changed(settings)
        if changed:
            self._cancel()  # solved under the old settings: not wanted any more
        old, self.settings = self.settings, settings
        if settings.tolerance != old.tolerance:
            self.solver = ComIkSolver(model=settings.model, tolerance=settings.tolerance,
                                      hip_yaw_pitch=settings.hip_yaw_pitch)
        if "feet" in changed or "other_foot_yaw" in changed:
            self.stance = self._stance_with(settings.feet, settings.other_foot_yaw)
        self._final_key = None  # the next tick solves again under the new settings
        self._motion_settings_changed(changed)
        return changed
