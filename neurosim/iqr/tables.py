"""The IQR → neurosim tables: type names, parameter names and state names.

Mapping (IQR → neurosim)
------------------------
=========================================  ========================================================
IQR                                        neurosim
=========================================  ========================================================
``System@name``, ``Note``                  ``name``, ``doc``
``System@cylesPerSecond`` (sic) > 0        ``dt: 1/cps`` plus a comment (0: no ``dt``, a comment)
``Process@name`` + ``Group*``              ``processes: {NAME: {groups: ...}}``
``Module`` (hardware/video I/O)            a commented-out ``module:`` block (type, params,
                                           inputs ← InputFromGroup, outputs ← OutputToGroup XRefs)
``Group@name``; ids in references          group name (made unique and YAML-safe); ids → names
``TopologyRect hcount vcount``             ``shape: [hcount, vcount]``
``cylinderVert`` / ``cylinderHor``         ``topology: {type: rect, wrap_x / wrap_y: true}``
``TopologySparse Point*``                  ``topology: {type: sparse, points: [[x, y], ...]}``
                                           (sites with x <= 0 or y <= 0 dropped, as IQR)
``TopologyHex`` (disabled in IQR)          a rectangle of the same size + a comment
``neuronLinearThreshold``                  ``linear_threshold``
``neuronIntegrateFire``                    ``integrate_fire``
``neuronRandomSpike``                      ``random_spike``
``neuronSigmoid``                          ``sigmoid``
``neuronPyramidApicalShunt``               ``pyramidal_apical_shunt``
unknown (user-defined) neuron type         ``linear_threshold`` + a WARNING comment
``excGain inhGain vmPrs clipVm``           ``exc_gain inh_gain persistence clip``
``vmMin vmMax probability threshold``      ``vm_min vm_max probability threshold``
``spkAmpl vmReset midpoint slope``         ``spike_amplitude reset midpoint slope``
``Connection@type``                        ``kind`` (anything but inhibitory/modulatory:
                                           excitatory, as IQR)
``PatternMapped@type`` + 2× All/Region     ``pattern: {type: mapped, mode, source, target}``
``PatternForeach`` All/Region/List         ``pattern: {type: foreach, source, target}``
                                           (``all``, ``{region: [x, y, w, h]}``, ``{points: ...}``)
``PatternTuples Tuple*``                   ``pattern: {type: tuples, tuples: [{source, target}]}``
``ArbRect``/``ArbEllipse`` w h             ``rect``/``ellipse`` ``width height``
``Arb*Window`` inner*/outer*               ``rect_window``/``ellipse_window`` ``inner_width ...``
``ArbRandom count``, ``ArbAll``            ``random count``, ``all``
``direction``, ``init..._probability``     ``direction``, ``initialization_probability``
``FunUniform value``                       ``uniform value``
``FunLinear min max``                      ``linear min max``
``FunGaussian min max sigma``              ``gaussian min max sigma``
``FunBlock min max width``                 ``block min max width`` (``height`` is unused by IQR)
``FunRandom max`` (not ``probability``)    ``random max``
missing ``AttenuationFunction``            ``attenuation: {type: uniform, value: 0.0}``
``FunKernel`` (not implemented in IQR)     ``uniform 0`` + a comment
``synapseFixedWeight``                     ``fixed weight``
``synapseUniformFixedWeight``              ``fixed weight``
``synapseHebbian lrate``                   ``hebbian learning_rate`` (IQR's ``decay`` is ignored
                                           by IQR: a comment, so the dynamics stay IQR's)
``XRefHolder Freedback`` (sic)             ``feedback: {postact: act}`` (``apicalShunt`` →
                                           ``apical_shunt``)
``synapseApicalShunt``                     ``apical_shunt``
``synapseTest``, unknown synapse           ``fixed`` (weight kept) + a comment
=========================================  ========================================================

Values IQR accepts but neurosim's real ranges reject are clamped into range, with a comment;
values that are not numbers are dropped (the default applies), with a comment. Diagram layout,
colours, the hostname/port relics, ``syncPlots`` and the remote-control port are dropped.
"""

from __future__ import annotations

__all__ = [
    "ARBORIZATION_TYPES",
    "ARB_COMMON",
    "FEEDBACK_INPUTS",
    "FUNCTION_TYPES",
    "KINDS",
    "NEURON_PARAMS",
    "NEURON_TYPES",
    "STATE_NAMES",
    "SYNAPSE_PARAMS",
    "SYNAPSE_TYPES",
]

#: IQR neuron type → neurosim neuron type
NEURON_TYPES = {
    "neuronLinearThreshold": "linear_threshold",
    "neuronIntegrateFire": "integrate_fire",
    "neuronRandomSpike": "random_spike",
    "neuronSigmoid": "sigmoid",
    "neuronPyramidApicalShunt": "pyramidal_apical_shunt",
}

#: IQR neuron parameter → neurosim neuron parameter
NEURON_PARAMS = {
    "excGain": "exc_gain",
    "inhGain": "inh_gain",
    "vmPrs": "persistence",
    "clipVm": "clip",
    "vmMin": "vm_min",
    "vmMax": "vm_max",
    "probability": "probability",
    "threshold": "threshold",
    "spkAmpl": "spike_amplitude",
    "vmReset": "reset",
    "midpoint": "midpoint",
    "slope": "slope",
}

#: IQR synapse type → neurosim synapse type
SYNAPSE_TYPES = {
    "synapseFixedWeight": "fixed",
    "synapseUniformFixedWeight": "fixed",
    "synapseHebbian": "hebbian",
    "synapseApicalShunt": "apical_shunt",
}

#: IQR synapse parameter → neurosim synapse parameter
SYNAPSE_PARAMS = {"weight": "weight", "lrate": "learning_rate"}

#: IQR synapse feedback input → neurosim feedback input (None: unused by IQR, dropped)
FEEDBACK_INPUTS = {"postact": "postact", "apicalShunt": "apical_shunt", "apicalFeedback": None}

#: IQR neuron state names → neurosim state names
STATE_NAMES = {"act": "act", "vm": "vm", "shunt": "shunt", "backprop": "backprop",
               "excIn": "exc_in", "inhIn": "inh_in", "modIn": "mod_in"}

#: IQR arborization → (neurosim arborization, {IQR attribute: neurosim parameter})
ARBORIZATION_TYPES = {
    "ArbRect": ("rect", {"width": "width", "height": "height"}),
    "ArbEllipse": ("ellipse", {"width": "width", "height": "height"}),
    "ArbRectWindow": ("rect_window", {"innerwidth": "inner_width",
                                      "innerheight": "inner_height",
                                      "outerwidth": "outer_width",
                                      "outerheight": "outer_height"}),
    "ArbEllipseWindow": ("ellipse_window", {"innerwidth": "inner_width",
                                            "innerheight": "inner_height",
                                            "outerwidth": "outer_width",
                                            "outerheight": "outer_height"}),
    "ArbRandom": ("random", {"count": "count"}),
    "ArbAll": ("all", {}),
}
#: the attributes every arborization has (the same names in both)
ARB_COMMON = {"direction": "direction", "initialization_probability": "initialization_probability"}

#: IQR function → (neurosim function, {IQR attribute: neurosim parameter})
FUNCTION_TYPES = {
    "FunUniform": ("uniform", {"value": "value"}),
    "FunLinear": ("linear", {"min": "min", "max": "max"}),
    "FunGaussian": ("gaussian", {"min": "min", "max": "max", "sigma": "sigma"}),
    "FunBlock": ("block", {"min": "min", "max": "max", "width": "width"}),
    "FunRandom": ("random", {"max": "max"}),
}

#: the connection kinds (IQR ``Connection@type``)
KINDS = ("excitatory", "inhibitory", "modulatory")
