# The smooth porosity model and its Ceres closure (Ceres is used only here).
find_package(Ceres REQUIRED)
fgs_module(porosity DEPS fgs_geometry PRIVATE_DEPS Ceres::ceres)
