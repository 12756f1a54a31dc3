"""ParaView: the flap run's fluid, solid and interface together, at the same times.

    paraview --script=cases/perpendicular_flap/paraview_state.py      (from the repository root)

after ``make run``. Opens build/runs/perpendicular_flap/fluid/fluid.foam (OpenFOAM time folders,
the moved mesh included), solid/displacement.bp (the flap as VTX, ADIOS2) and interface.xdmf (the
coupling interface, meshio XDMF: the solid's wet points with Displacement, the fluid's Force
mapped onto them and the window's last residuals); the solid and the interface are warped by
their displacement. Run with paraview.simple only (pvpython or the GUI's --script); not part of
the project's Python environment.
"""

import os

from paraview.simple import (ADIOS2VTXReader, ColorBy, GetActiveViewOrCreate, GetAnimationScene,
                             OpenFOAMReader, Render, ResetCamera, Show, WarpByVector, XDMFReader)

RUN = os.path.join(os.getcwd(), "build", "runs", "perpendicular_flap")

view = GetActiveViewOrCreate("RenderView")
fluid = OpenFOAMReader(registrationName="fluid", FileName=os.path.join(RUN, "fluid", "fluid.foam"))
ColorBy(Show(fluid, view), ("CELLS", "U", "Magnitude"))
solid = ADIOS2VTXReader(registrationName="solid", FileName=os.path.join(RUN, "solid", "displacement.bp"))
Show(WarpByVector(registrationName="solid deformed", Input=solid, Vectors=["POINTS", "u_n"]), view)
interface = XDMFReader(registrationName="interface", FileNames=[os.path.join(RUN, "interface.xdmf")])
points = Show(WarpByVector(registrationName="interface deformed", Input=interface,
                           Vectors=["POINTS", "Displacement"]), view)
points.SetRepresentationType("Points")
points.PointSize = 4
GetAnimationScene().UpdateAnimationUsingDataTimeSteps()
ResetCamera()
Render()
