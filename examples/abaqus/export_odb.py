# ruff: noqa: UP031  (percent formats: Abaqus versions before 2024 run Python 2.7)
"""Export the modes of an Abaqus ``*FREQUENCY`` step from an ``.odb`` to a UFF file.

NOT TESTED HERE: it needs Abaqus' own Python (``abaqus python export_odb.py job.odb``),
which the contactsim test machines do not have. It writes ASCII UFF datasets 2411 (nodes)
and 55 (normal modes, with the generalised mass GM of each mode, since Abaqus normalises to
unit displacement by default), which ``contactsim import uff modes.unv mass.csv`` reads with
a lumped nodal mass (``mass.csv``: node,mass lines, e.g. the row sums of the
``*MATRIX GENERATE`` mass matrix). The matrices route (``contactsim import abaqus
job_STIF1.mtx job_MASS1.mtx job.inp job.dat``) needs no Abaqus Python and is tested.

    abaqus python export_odb.py job.odb [STEP_NAME] [INSTANCE_NAME]
"""

import sys

from odbAccess import openOdb  # Abaqus Python only


def main():
    odb = openOdb(sys.argv[1], readOnly=True)
    step = odb.steps[sys.argv[2]] if len(sys.argv) > 2 else odb.steps.values()[-1]
    inst = (
        odb.rootAssembly.instances[sys.argv[3]]
        if len(sys.argv) > 3
        else odb.rootAssembly.instances.values()[0]
    )
    out = open(sys.argv[1].rsplit(".", 1)[0] + "_modes.unv", "w")
    out.write("%6i\n%6i%74s\n" % (-1, 2411, " "))
    for nd in inst.nodes:
        out.write("%10i%10i%10i%10i\n" % (nd.label, 0, 0, 1))
        out.write("%25.16e%25.16e%25.16e\n" % tuple(nd.coordinates))
    out.write("%6i\n" % -1)
    gm = {}
    for region in step.historyRegions.values():
        if "GM" in region.historyOutputs:
            for mode, value in region.historyOutputs["GM"].data:
                gm[int(mode)] = value
    for k, frame in enumerate(step.frames[1:], start=1):
        freq = frame.frequency
        u = frame.fieldOutputs["U"].getSubset(region=inst)
        out.write("%6i\n%6i%74s\n" % (-1, 55, " "))
        for line in ("odb export", "mode %d" % k, "", "", ""):
            out.write("%-80s\n" % line)
        out.write("%10i%10i%10i%10i%10i%10i\n" % (1, 2, 2, 8, 2, 3))
        out.write("%10i%10i%10i%10i\n" % (2, 4, 1, k))
        out.write("%13.5e%13.5e%13.5e%13.5e\n" % (freq, gm.get(k, 0.0), 0.0, 0.0))
        for v in u.values:
            out.write("%10i\n" % v.nodeLabel)
            out.write("%13.5e%13.5e%13.5e\n" % tuple(v.data[:3]))
        out.write("%6i\n" % -1)
    out.close()


if __name__ == "__main__":
    main()
