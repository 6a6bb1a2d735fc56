"""Hardware in the loop: the controller and the twin as two processes joined by the bridge.

:mod:`~aquawalk.hil.control_node` is ``aquawalk control`` (the walking controller behind a
:class:`~aquawalk.bridge.link.ControllerLink`); :mod:`~aquawalk.hil.sim_robot` is
``aquawalk sim-robot`` (the twin as a stand-in robot behind a
:class:`~aquawalk.bridge.link.RobotLink`). A real robot takes the sim-robot's place by speaking
the protocol of ``docs/protocol.md``.
"""
