/* commands.c - `ptpb help NAME` for the tool subcommands (commands.h). */
#include "commands.h"

#include <stdio.h>
#include <string.h>

int cmd_tool_help(const char *name)
{
    static const struct {
        const char *name, *usage;
    } table[] = {
        {"video", cmd_video_usage},
        {"profile", cmd_profile_usage},
        {"streak", cmd_streak_usage},
        {"view", cmd_view_usage},
        {"converge", cmd_converge_usage},
        {"backproject", cmd_backproject_usage},
        {"sensor", cmd_sensor_usage},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++) {
        if (strcmp(name, table[i].name) == 0) {
            fputs(table[i].usage, stdout);
            return 0;
        }
    }
    return -1;
}
