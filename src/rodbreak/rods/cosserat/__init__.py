"""The shear-deformable Cosserat rod (Simo-Reissner kinematics) as a rod model: 'cosserat'. Its state
is declared in state, its rod object in rod, its model (rods.base.RodModel) in model; its compiled
kernels are the package rodbreak.rods.cosserat.kernels. (model is imported on first use.)"""
