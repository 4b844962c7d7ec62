"""The Foxglove layout shipped as docs/foxglove-layout.json, built with foxglove-sdk's layout types.

A 3-D panel in `map` (ENU) with the vehicle's odometry (an arrow), the mission's markers and the
path flown; plots of surge (body-frame forward speed), roll, the applied wrench, and the disturbance
observer's estimate beside the wave force the plant applies (both base_link FLU; the estimate is
published only with controller.observer.enabled, and it also holds what the model gets wrong). Roll is not a
field of any message (the odometry carries a quaternion), so a user script in the layout turns the
odometry's orientation into roll in degrees (REP 103: roll about the forward axis is the same angle
in FLU as in the paper's FRD). Works for a live run (`auv-sil run --foxglove`) and for a bag alike.
Regenerate the file with `python -m auv_sim.graph.foxglove_layout docs/foxglove-layout.json`;
a test checks that the shipped file is what this module builds.
"""

import json
import sys

import foxglove.layouts as fl

from auv_msgs_py.core.frames import MAP_FRAME
from auv_msgs_py.ros.topics import (
    DISTURBANCE,
    DISTURBANCE_ESTIMATE,
    MARKERS,
    ODOM,
    PATH_FLOWN,
    REFERENCE,
    WRENCH_APPLIED,
)

ROLL_TOPIC = "/foxglove_script/auv_roll"
ROLL_SCRIPT = f"""// Roll of the vehicle in degrees, from {ODOM}'s orientation (ENU map, FLU base_link).
import {{ Input }} from "./types";

type Output = {{ roll_deg: number }};

export const inputs = ["{ODOM}"];
export const output = "{ROLL_TOPIC}";

export default function script(event: Input<"{ODOM}">): Output {{
  const q = event.message.pose.pose.orientation;
  const roll = Math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y));
  return {{ roll_deg: (roll * 180) / Math.PI }};
}}
"""
SURGE = f"{ODOM}.twist.twist.linear.x"
FORCES = [f"{WRENCH_APPLIED}.wrench.force.{axis}" for axis in "xyz"]
TORQUES = [f"{WRENCH_APPLIED}.wrench.torque.{axis}" for axis in "xyz"]
ESTIMATED = [f"{DISTURBANCE_ESTIMATE}.wrench.force.{axis}" for axis in "xyz"]
WAVE_FORCES = [f"{DISTURBANCE}.wrench.force.{axis}" for axis in "xyz"]


def _plot(title, series, timestamp_method=None):
    """A time plot; `timestamp_method="headerStamp"` plots a stamped message at its header stamp, the
    sample it belongs to, rather than when it was logged (the plant sends what it applied over
    [t_k, t_k+1), stamped t_k, after the state of t_k+1: logged at t_k+1)."""
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=value, label=label, enabled=True, timestamp_method=timestamp_method)
               for value, label in series],
        show_legend=True, x_axis_val="timestamp"))


def layout():
    """The layout: the 3-D view on the left, the five plots stacked on the right."""
    three_d = fl.ThreeDeePanel(title=f"3-D ({MAP_FRAME}, ENU)", config=fl.ThreeDeeConfig(
        follow_tf=MAP_FRAME, fixed_frame=MAP_FRAME, follow_mode="follow-none",
        camera_state=fl.ThreeDeeCameraState(distance=90.0, phi=55.0, theta_offset=-30.0,
                                            target_offset=(40.0, 35.0, -10.0), perspective=True),
        layers={"grid": fl.BaseRendererGridLayerSettings(visible=True, frame_id=MAP_FRAME, size=100.0,
                                                         divisions=20, position=(40.0, 40.0, 0.0))},
        topics={
            ODOM: fl.BaseRendererPoseTopicSettings(visible=True, type="arrow", arrow_scale=(3.0, 0.4, 0.4),
                                                   color="#ffd000"),
            MARKERS: fl.BaseRendererRosMarkerTopicSettings(visible=True),
            PATH_FLOWN: fl.BaseRendererPosesTopicSettings(visible=True, type="line", line_width=0.15),
            REFERENCE: fl.BaseRendererPoseTopicSettings(visible=False),
        }))
    plots = [
        _plot("surge u [m/s]", [(SURGE, "u")], "headerStamp"),
        _plot("roll [deg]", [(f"{ROLL_TOPIC}.roll_deg", "roll")]),     # the script's output: no header
        _plot("tau: force [N]", [(path, f"tau {axis}") for path, axis in zip(FORCES, ("X", "Y", "Z"))],
              "headerStamp"),
        _plot("tau: moment [N m]", [(path, f"tau {axis}") for path, axis in zip(TORQUES, ("K", "M", "N"))],
              "headerStamp"),
        _plot("disturbance: force [N]", [*((path, f"d_hat {axis}") for path, axis in zip(ESTIMATED, "XYZ")),
                                         *((path, f"wave {axis}") for path, axis in zip(WAVE_FORCES, "XYZ"))],
              "headerStamp"),
    ]
    return fl.Layout(
        content=fl.SplitContainer(direction="row", items=[
            fl.SplitItem(proportion=3, content=three_d),
            fl.SplitItem(proportion=2, content=fl.SplitContainer(
                direction="column", items=[fl.SplitItem(proportion=1, content=plot) for plot in plots]))]),
        user_scripts={"auv_roll": fl.UserScript(name="AUV roll (deg)", source_code=ROLL_SCRIPT)})


def layout_json():
    """The layout as the shipped file holds it (indented, one trailing newline)."""
    return json.dumps(json.loads(layout().to_json()), indent=2) + "\n"


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python -m auv_sim.graph.foxglove_layout OUTPUT.json")
    with open(sys.argv[1], "w") as out:
        out.write(layout_json())
