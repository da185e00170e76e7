#include <grainflow/grainflow.hpp>
#include <cstdio>
int main() {
    auto column = grainflow::geometry::Column::cylinder(0.14, 0.45);
    std::printf("area %.6f\n", column.cross_section_area());
    return column.walls().size() == 3 ? 0 : 1;
}
