"""The discrete elastic rod (Bergou et al. 2008, 2010) as a rod model: 'kirchhoff', the paper's
rod and the default. Its state is declared in state, its model (rods.base.RodModel) in model; its
compiled kernels are the package rodbreak.rods.der.kernels. (model is imported on first use: the kernels
import state, so this package stays light.)"""
