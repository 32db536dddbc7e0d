// Shadow-volume faces counted in the stencil buffer (pass_shadow.c: front faces +1, back
// faces -1 where they are in front of the visible surface); nothing is written here.
void main() {}
